"""Reference trajectories of flex2 (section 3): the state x̃(t) and its rate dx̃/dt.

- ``point`` (3.1): x̃1 = x̃5 = π/3, x̃3 = x̃7 = π/2, velocities 0 (another set point may be given).
- ``rotating`` (3.2–3.5, the non-ideal excitation): x̃1 = x̃5 = π/3, x̃3 = x̃7 = sin t + t,
  x̃4 = x̃8 = cos t + 1. Link 2 spins: the angle grows without bound and is never wrapped.
"""
from __future__ import annotations

import math

import numpy as np

REFERENCES = ("point", "rotating")
POINT = (math.pi / 3, math.pi / 2)    # section 3.1's link angles [rad]


def reference(kind: str, t: float, set_point=POINT) -> tuple[np.ndarray, np.ndarray]:
    """(x̃(t), dx̃/dt(t)) in the 8-state order of flex2; `set_point`: the link angles held (θ̃1, θ̃2; rotating
    uses θ̃1 only), the motors' angles equal to them."""
    a1 = float(set_point[0])
    if kind == "point":
        b = float(set_point[1])
        return np.array([a1, 0.0, b, 0.0, a1, 0.0, b, 0.0]), np.zeros(8)
    if kind == "rotating":
        q, v, a = math.sin(t) + t, math.cos(t) + 1.0, -math.sin(t)
        return (np.array([a1, 0.0, q, v, a1, 0.0, q, v]),
                np.array([0.0, 0.0, v, a, 0.0, 0.0, v, a]))
    raise ValueError(f"reference must be one of {REFERENCES}, got {kind!r}")
