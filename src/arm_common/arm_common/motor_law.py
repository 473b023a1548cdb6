"""The law a motor drive executes over one control step.

`zoh` mode sends only `current` (held over the step). `policy` mode adds a feedback gain and the reference
with its rate, so the drive (here: the simulator, integrating the law with the plant) evaluates

    U(t_k + τ) = clip(current + gain · (reference + reference_rate·τ − x(t_k + τ)),  ±current_limit)

for τ ∈ [0, Ts): setpoint-plus-gains commands, as real drives execute between supervisory updates.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MotorLaw:
    current: np.ndarray                        # (n_inputs,) held current [A]
    gain: np.ndarray | None = None             # (n_inputs, n_states) [A per state unit], None in zoh mode
    reference: np.ndarray | None = None        # (n_states,) reference state at the step's start
    reference_rate: np.ndarray | None = None   # (n_states,) its time derivative over the step
    current_limit: float = np.inf              # |U| bound [A]; inf = unlimited

    @property
    def has_feedback(self) -> bool:
        return self.gain is not None

    def unclipped_current(self, x: np.ndarray, tau: float) -> np.ndarray:
        if self.gain is None:
            return self.current
        return self.current + self.gain @ (self.reference + self.reference_rate * tau - x)

    def current_at(self, x: np.ndarray, tau: float) -> np.ndarray:
        U = self.unclipped_current(x, tau)
        if math.isfinite(self.current_limit):   # math's, not numpy's: this runs at every sub-step
            U = np.clip(U, -self.current_limit, self.current_limit)
        return U

    def saturated(self, x: np.ndarray, tau: float) -> np.ndarray:
        """Which inputs sit at the limit (their feedback path is then open)."""
        return np.abs(self.unclipped_current(x, tau)) >= self.current_limit
