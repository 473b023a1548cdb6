"""flex1 as the simulator runs it: the model of `arm_flex1.model` behind the sim's plant protocol.

Only `zoh`: the current of a step is held over it, and the step is `substeps` fixed RK4 sub-steps. The fastest
mode is ≈ 63 rad/s with the defaults; over the 3 s flex1-step run, 10 sub-steps of 0.1 ms stay within 2·10⁻¹² rad
of 1000 sub-steps (1 sub-step: 2·10⁻⁸ rad).
/joint_states: `link` and `motor` carry (q1, q̇1) and (q2, q̇2); as effort, the spring torque on the link
k (q2 − q1) and the motor torque k_t i of the step that ended at this state [N·m] (the stack's convention).
"""
from __future__ import annotations

import numpy as np

from arm_common.parameters import Param
from arm_flex1.model import FLEX1_MODEL_PARAMETERS, JOINT_NAMES, MOTOR_NAMES, Flex1Params, derivative

FLEX1_SIM_PARAMETERS = FLEX1_MODEL_PARAMETERS + (
    Param("x0", "float_array", [0.0, 0.0, 0.0, 0.0], "initial state (q1, q̇1, q2, q̇2); hanging at rest by default",
          "rad, rad/s", min=-100.0, max=100.0, length=4),
    Param("substeps", "int", 10, "RK4 sub-steps per control period", min=1, max=100_000),
)


class Flex1Plant:
    """The immutable model, the period and its RK4 sub-steps (the state lives outside)."""

    joint_names = JOINT_NAMES
    motor_names = MOTOR_NAMES
    supports_policy = False

    def __init__(self, params: Flex1Params, period: float, substeps: int, x0=(0.0, 0.0, 0.0, 0.0)):
        self.params = params
        self.h = float(period) / int(substeps)
        self.substeps = int(substeps)
        self.x0 = np.array(x0, dtype=float).reshape(4)

    def initial_state(self) -> np.ndarray:
        return self.x0.copy()

    def step(self, x: np.ndarray, law) -> np.ndarray:
        """x after one period with the law's current held."""
        p, h, i = self.params, self.h, float(law.current[0])
        for _ in range(self.substeps):
            k1 = derivative(p, x, i)
            k2 = derivative(p, x + 0.5 * h * k1, i)
            k3 = derivative(p, x + 0.5 * h * k2, i)
            k4 = derivative(p, x + h * k3, i)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def measure(self, x: np.ndarray, current: np.ndarray):
        """(positions, velocities, efforts) of (link, motor)."""
        p = self.params
        effort = np.array([p.k * (x[2] - x[0]), p.k_t * float(np.asarray(current, dtype=float)[0])])
        return x[0::2], x[1::2], effort


def plant_from_config(config: dict) -> Flex1Plant:
    return Flex1Plant(Flex1Params.from_config(config), config["Ts"], config["substeps"], config["x0"])
