"""LQR-PID: state feedback on the tracking error plus integral action on some of its entries.

    e   = x̃ − x
    u   = K e + K_i z,     ż = e[integrated]          (K_i optional)

x is the stack's state vector: (position, velocity) of each joint of /joint_states in turn, so the positions
are x[0::2]. K (motors × states) and K_i (motors × integrated) come from an arm's design (flex2: the
dissertation's eqs 2.51–2.53; an arm from a URDF: LQR on its linearisation); this law only executes them.
Anti-windup: the integral stops while the total current sits at `current_limit` and the error would push it
further (conditional integration), so a limited drive does not wind up.

In `zoh` mode `current(x, x̃)` gives the current to hold over the step. In `policy` mode `law(...)` hands the
drive the gain, the reference and its rate, and the held integral current, to execute over the step.
"""
from __future__ import annotations

import numpy as np

from arm_common.motor_law import MotorLaw


class LqrPid:
    def __init__(self, K: np.ndarray, Ki: np.ndarray | None = None, current_limit: float = np.inf,
                 integrated=None):
        """`integrated`: the state entries whose errors are integrated (default: every position, x[0::2])."""
        self.K = np.asarray(K, dtype=float)
        self.Ki = None if Ki is None else np.asarray(Ki, dtype=float)
        self.current_limit = current_limit
        self.integrated = list(range(0, self.K.shape[1], 2) if integrated is None else integrated)
        self.z = np.zeros(len(self.integrated))

    def error(self, x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
        return np.asarray(x_ref, dtype=float) - np.asarray(x, dtype=float)

    def integral_current(self) -> np.ndarray:
        return np.zeros(self.K.shape[0]) if self.Ki is None else self.Ki @ self.z

    def current(self, x: np.ndarray, x_ref: np.ndarray, rate=None) -> np.ndarray:
        """The PD + integral current for state x and reference x̃ (before integrating this step); the
        reference's rate is not used (a state feedback needs none)."""
        return self.K @ self.error(x, x_ref) + self.integral_current()

    def law(self, x_ref: np.ndarray, x_ref_rate: np.ndarray) -> MotorLaw:
        """The feedback law for `policy` mode: the drive evaluates K(x̃(τ) − x(τ)) itself over the step."""
        return MotorLaw(current=self.integral_current(), gain=self.K,
                        reference=np.asarray(x_ref, dtype=float),
                        reference_rate=np.asarray(x_ref_rate, dtype=float))

    def integrate(self, x: np.ndarray, x_ref: np.ndarray, dt: float, applied_current=None) -> None:
        """Advance ż = e[integrated] by one step (forward Euler on the sampled error), with conditional
        anti-windup."""
        if self.Ki is None:
            return
        dz = self.error(x, x_ref)[self.integrated] * dt
        if applied_current is not None and np.isfinite(self.current_limit):
            pushing = np.abs(applied_current) >= self.current_limit
            if pushing.any():
                # Freeze the integral where it would drive a saturated motor further into its limit.
                growth = self.Ki @ dz
                if np.any(pushing & (np.sign(growth) == np.sign(applied_current))):
                    return
        self.z = self.z + dz
