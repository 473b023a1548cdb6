"""LQR-PID: the state-feedback PD of eqs 2.51–2.53 plus integral action on the position errors.

    e   = x̃ − x                                  (e1 … e8)
    u   = K e + K_i z,   ż = (e1, e3, e5, e7)      (integral optional, `pid_ff`)

K (2×8) comes from `flex2_gains.design`; K_i (2×4) are the published integral gains. Anti-windup: the
integral stops integrating while the total current sits at `current_limit` and the error would push it
further (conditional integration), so a limited drive does not wind up.

In `zoh` mode `current(x, x̃)` gives the current to hold over the step. In `policy` mode `law(...)` hands the
drive the gain, the reference and its rate, and the held integral current, to execute over the step.
"""
from __future__ import annotations

import numpy as np

from arm_common.motor_law import MotorLaw

from arm_control.flex2 import gains
from arm_control.flex2.gains import INTEGRATED_STATES
from arm_models.flex2.model import Flex2Params


class LqrPid:
    def __init__(self, K: np.ndarray, Ki: np.ndarray | None = None, current_limit: float = np.inf):
        self.K = np.asarray(K, dtype=float)
        self.Ki = None if Ki is None else np.asarray(Ki, dtype=float)
        self.current_limit = current_limit
        self.z = np.zeros(len(INTEGRATED_STATES))

    def error(self, x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
        return np.asarray(x_ref, dtype=float) - np.asarray(x, dtype=float)

    def integral_current(self) -> np.ndarray:
        return np.zeros(self.K.shape[0]) if self.Ki is None else self.Ki @ self.z

    def current(self, x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
        """The PD + integral current for state x and reference x̃ (before integrating this step)."""
        return self.K @ self.error(x, x_ref) + self.integral_current()

    def law(self, x_ref: np.ndarray, x_ref_rate: np.ndarray) -> MotorLaw:
        """The feedback law for `policy` mode: the drive evaluates K(x̃(τ) − x(τ)) itself over the step."""
        return MotorLaw(current=self.integral_current(), gain=self.K,
                        reference=np.asarray(x_ref, dtype=float),
                        reference_rate=np.asarray(x_ref_rate, dtype=float))

    def integrate(self, x: np.ndarray, x_ref: np.ndarray, dt: float, applied_current=None) -> None:
        """Advance ż = e_pos by one step (forward Euler on the sampled error), with conditional anti-windup."""
        if self.Ki is None:
            return
        e_pos = self.error(x, x_ref)[list(INTEGRATED_STATES)]
        dz = e_pos * dt
        if applied_current is not None and np.isfinite(self.current_limit):
            pushing = np.abs(applied_current) >= self.current_limit
            if pushing.any():
                # Freeze the integral where it would drive a saturated motor further into its limit.
                growth = self.Ki @ dz
                if np.any(pushing & (np.sign(growth) == np.sign(applied_current))):
                    return
        self.z = self.z + dz


# The parameters that hold each LQR design's weights (diagonals of Q and R).
DESIGN_WEIGHTS = {"lqr": ("lqr_Q", "lqr_R"), "dlqr": ("dlqr_Q", "dlqr_R")}


def law_from_config(c: dict) -> tuple[LqrPid, dict]:
    """The law of an `lqr_pid` configuration and its design record (K, K_i, Q, R, mode: what the run used).

    ValueError when the gains and the integral action do not fit (the published K_i belongs to the published K)."""
    params = Flex2Params.from_config(c)
    Q = R = None
    if c["gains"] in DESIGN_WEIGHTS and DESIGN_WEIGHTS[c["gains"]][0] in c:
        Q, R = (np.diag(c[name]) for name in DESIGN_WEIGHTS[c["gains"]])
    design = gains.design(params, c["gains"], c["Ts"], Q, R)
    K = design["K"]
    Ki = gains.integral_gain(K, *gains.operating_linearisation(params)) if c["integral"] else None
    record = {k: v for k, v in design.items() if k != "K"}
    record.update(K=K.tolist(), Ki=None if Ki is None else Ki.tolist(), command=c["command"])
    return LqrPid(K, Ki, c["current_limit"]), record
