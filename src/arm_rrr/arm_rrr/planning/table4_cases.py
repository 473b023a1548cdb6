"""The cases of Table 4 of the rrr source: what each fixes and what its optimiser varies; the published rows.

Cases 1 and 2 resolve the redundancy locally (W = M, W = M²), each in eight situations a-h; cases 3 and 4
optimise the five vertex orientations (the weighted and the plain torque norm); case 5 prescribes the
orientations (α_1A, 60°, 45°, 22.5°, 18°) with α_1A = 0°, 15°, 30° (section 4.2).
"""
from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np

CASE5_LATER_ALPHAS_DEG = (60.0, 45.0, 22.5, 18.0)  # vertices 2, 3, 4, 1 (end) of case 5 (section 4.2)


class Table4Case(NamedTuple):
    """One row of the source's Table 4: resolution method, fixed k (None: optimised or not applicable), fixed
    α_1A in degrees (None: optimised), and what the optimiser varies ((), ("k",), ("alpha_1a",), …)."""

    method: str
    k: Optional[float]
    alpha_1a_deg: Optional[float]
    optimise: tuple


def _local_rows(prefix: str, method: str) -> dict:
    # Section 3.1 lists four situations (k = 0 / optimised × α_1A fixed / optimised); Table 4 has eight letters.
    # Certain: a (k = 0, α_1A = 0°, visible row) and h (k and α_1A optimised, appendices F-I). Inferred, UNCERTAIN:
    # b-f pair k = 0 / k optimised at the fixed α_1A = 0°, 15°, 30° (the only fixed values the text names, those of
    # case 5), and g = k = 0 with α_1A optimised. Figure 10 shows c-f but not b: consistent with this reading, since
    # our optimum for 1b/2b is k = 0, i.e. the same run as 1a/2a.
    return {
        f"{prefix}a": Table4Case(method, 0.0, 0.0, ()),
        f"{prefix}b": Table4Case(method, None, 0.0, ("k",)),
        f"{prefix}c": Table4Case(method, 0.0, 15.0, ()),
        f"{prefix}d": Table4Case(method, None, 15.0, ("k",)),
        f"{prefix}e": Table4Case(method, 0.0, 30.0, ()),
        f"{prefix}f": Table4Case(method, None, 30.0, ("k",)),
        f"{prefix}g": Table4Case(method, 0.0, None, ("alpha_1a",)),
        f"{prefix}h": Table4Case(method, None, None, ("k", "alpha_1a")),
    }


TABLE4_CASES = {
    **_local_rows("1", "local_weighted"),
    **_local_rows("2", "local_unweighted"),
    "3": Table4Case("global_weighted", None, None, ("vertex_alphas",)),
    "4": Table4Case("global_unweighted", None, None, ("vertex_alphas",)),
    "5a": Table4Case("nonredundant", None, 0.0, ()),
    "5b": Table4Case("nonredundant", None, 15.0, ()),
    "5c": Table4Case("nonredundant", None, 30.0, ()),
}

# The published rows that are not held out (docs/sources.md): E, max|τ1|, max|τ2|, max|τ3| [N m].
TABLE4_PUBLISHED = {
    "1a": (51.03, 82.63, 32.31, 8.77),
    "2a": (48.63, 50.33, 30.00, 8.71),
    "5a": (66.65, 178.82, 28.20, 8.26),
}


def case5_vertex_alphas(alpha_1a: float) -> np.ndarray:
    """Vertex orientations of case 5: (α_1A, 60°, 45°, 22.5°, 18°) [rad], α_1A in rad."""
    return np.concatenate([[alpha_1a], np.radians(CASE5_LATER_ALPHAS_DEG)])
