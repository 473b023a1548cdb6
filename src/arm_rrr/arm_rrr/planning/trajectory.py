"""A planned joint trajectory of the rrr arm: what the planner hands the reference node and the report."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arm_rrr.planning.torque_metrics import torque_metrics


@dataclass(frozen=True)
class PlannedTrajectory:
    """Open-loop joint trajectory of one resolution: sample times t (N,) [s]; q [rad], qd [rad/s], qdd [rad/s²]
    and the inverse-dynamics torque tau [N m], each (N, 3). The arrays are read-only copies."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray

    def __post_init__(self):
        for name in ("t", "q", "qd", "qdd", "tau"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @property
    def E(self) -> float:
        """Mean over samples of √(τᵀτ) [N m] (eq 60)."""
        return torque_metrics(self.tau)[0]

    @property
    def tau_max(self) -> np.ndarray:
        """max |τ_i| per joint [N m]."""
        return torque_metrics(self.tau)[1]

    def index_at(self, t: float) -> int:
        """The sample nearest to time t [s], the first before the start and the last after the end (lockstep
        times fall on the grid, so a reference hands out the samples themselves, not interpolations)."""
        dt = self.t[1] - self.t[0] if len(self.t) > 1 else 1.0
        return int(np.clip(round((float(t) - self.t[0]) / dt), 0, len(self.t) - 1))
