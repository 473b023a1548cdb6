"""flex1's controller: LQR on the linearisation about the set point, plus the current that holds it there.

    i = i* − K (x − x*)        (x*, i*) = model.equilibrium(q1*),  K = control.lqr(A, B, Q, R)

with (A, B) = model.linearise(q1*). The feedforward i* makes the set point an equilibrium of the closed loop
(without it the link would settle where the feedback current balances gravity, off the set point); the LQR
makes it a stable one. Pure numpy and python-control: the node and the twin hold the same object.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arm_common.parameters import Param
from arm_flex1.model import FLEX1_MODEL_PARAMETERS, Flex1Params, equilibrium, linearise

FLEX1_CONTROLLER_PARAMETERS = FLEX1_MODEL_PARAMETERS + (
    Param("setpoint", "float", 1.0, "link angle to hold, from hanging down", "rad", min=-3.2, max=3.2),
    Param("Q", "float_array", [100.0, 1.0, 1.0, 0.01], "LQR state weights: the diagonal of Q for "
          "(q1, q̇1, q2, q̇2)", "1/rad², s²/rad²", min=0.0, max=1e12, length=4),
    Param("R", "float", 1.0, "LQR weight of the current", "1/A²", min=1e-12, max=1e12),
)


@dataclass(frozen=True)
class Flex1Lqr:
    K: np.ndarray          # (4,) feedback gain [A per state unit]
    x_star: np.ndarray     # (4,) the rest state on the set point
    i_star: float          # [A] the current that holds it
    poles: np.ndarray      # closed-loop poles of the linearisation [1/s]

    def current(self, x: np.ndarray) -> float:
        """The current for state x (a contiguous (4,) array, as node and twin build it)."""
        return self.i_star - float(self.K @ (x - self.x_star))


def design(params: Flex1Params, setpoint: float, Q, R: float) -> Flex1Lqr:
    """The LQR about the set point; ValueError when it does not stabilise the linearisation."""
    import control
    A, B = linearise(params, setpoint)
    try:
        K, _, poles = control.lqr(A, B, np.diag(np.asarray(Q, dtype=float)), np.array([[float(R)]]))
    except Exception as err:   # python-control raises several types for a Riccati equation with no solution
        raise ValueError(f"no LQR solution for Q = {list(Q)}, R = {R}: {err}") from err
    poles = np.asarray(poles)
    # python-control returns K = 0 for a mode no weight sees: an undamped one stays on the imaginary axis.
    if np.max(poles.real) >= -1e-8 * np.max(np.abs(poles)):
        raise ValueError(f"no stabilising LQR for Q = {list(Q)}, R = {R}: closed-loop poles "
                         f"{np.round(poles, 6).tolist()} (weigh every undamped mode)")
    x_star, i_star = equilibrium(params, setpoint)
    return Flex1Lqr(np.ascontiguousarray(np.asarray(K, dtype=float).reshape(4)), x_star, i_star, poles)


def controller_from_config(c: dict) -> tuple[Flex1Lqr, dict]:
    """The law of a `flex1_controller` configuration and its design as JSON-ready values."""
    law = design(Flex1Params.from_config(c), c["setpoint"], c["Q"], c["R"])
    info = {"controller": "lqr_gravity_ff", "setpoint": c["setpoint"], "K": law.K.tolist(), "Q": list(c["Q"]),
            "R": c["R"], "x_star": law.x_star.tolist(), "i_star": law.i_star,
            "closed_loop_poles": [[float(z.real), float(z.imag)] for z in law.poles]}
    return law, info


def state_of(position, velocity) -> np.ndarray:
    """x = (q1, q̇1, q2, q̇2) from the (link, motor) positions and velocities."""
    x = np.empty(4)
    x[0::2], x[1::2] = position, velocity
    return x
