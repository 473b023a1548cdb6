"""When a run has diverged: the state is not finite, or some |x_i| passed the limit (rad, rad/s, m...)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DivergenceCheck:
    limit: float = 1e4

    def diverged(self, x: np.ndarray) -> bool:
        largest = float(np.maximum.reduce(np.abs(x), axis=None))   # NaN propagates, an inf is the largest
        return not math.isfinite(largest) or largest > self.limit

    def describe(self, t: float) -> str:
        return f"diverged at t={t:.6f} s (|x| > {self.limit:g} or not finite)"
