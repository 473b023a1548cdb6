"""When a run has diverged: the state is not finite, or some |x_i| passed the limit (rad, rad/s, m...)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DivergenceCheck:
    limit: float = 1e4

    def diverged(self, x: np.ndarray) -> bool:
        return not np.all(np.isfinite(x)) or float(np.max(np.abs(x))) > self.limit

    def describe(self, t: float) -> str:
        return f"diverged at t={t:.6f} s (|x| > {self.limit:g} or not finite)"
