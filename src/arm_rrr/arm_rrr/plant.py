"""The RRR arm as the simulator runs it: `RrrPlant` (rigid dynamics, RK4) driven by motor currents.

Each joint has a motor of torque constant k_t: τ = k_t · i, i the current the driver holds over the step (zoh
only; the rigid arm has no policy law). The plant is always the textbook (rigid-body) inertia: the published
M11 (appendix F) is not the inertia of any body and does not conserve energy, so it is never simulated (it is
the planner's option, for the reproduction of Table 4; docs/rrr.md). /joint_states carries q, q̇ and, as effort,
the joint torque k_t·i held over the step that led to the state [N·m].
"""
from __future__ import annotations

import numpy as np

from arm_common.parameters import Param
from arm_rrr.model import RrrPlant
from arm_rrr.parameters import (JOINT_NAMES, MOTOR_NAMES, RRR_MODEL_PARAMETERS, RRR_MOTOR_PARAMETERS,
                                      model_from_config)

RRR_SIM_PARAMETERS = RRR_MODEL_PARAMETERS + RRR_MOTOR_PARAMETERS + (
    Param("q0", "float_array", [0.0, 0.0, 0.0], "initial joint angles (the stack sets the planned start), at rest",
          "rad", min=-100.0, max=100.0, length=3),
    Param("friction", "float_array", [0.0, 0.0, 0.0], "viscous joint friction B (the source has none)",
          "N·m·s/rad", min=0.0, max=1e4, length=3),
    Param("max_substep", "float", 2.5e-4, "longest RK4 sub-step inside one control period", "s",
          min=1e-7, max=0.1),
)


class RrrSimPlant:
    """The plant protocol of arm_sim.plants over `RrrPlant`: state x = (q, q̇), input the motor currents."""

    joint_names = JOINT_NAMES
    motor_names = MOTOR_NAMES
    supports_policy = False

    def __init__(self, plant: RrrPlant, period: float, k_t: float, q0):
        self.plant = plant
        self.period = float(period)
        self.k_t = float(k_t)
        self.q0 = np.array(q0, dtype=float).reshape(3)

    def initial_state(self) -> np.ndarray:
        return self.plant.initial_state(self.q0)

    def torque(self, current) -> np.ndarray:
        return self.k_t * np.asarray(current, dtype=float)

    def step(self, x: np.ndarray, law) -> np.ndarray:
        return self.plant.step(x, self.torque(law.current), self.period)

    def measure(self, x: np.ndarray, current: np.ndarray):
        return x[:3], x[3:], self.torque(current)


def plant_from_config(config: dict) -> RrrSimPlant:
    plant = RrrPlant(model_from_config(config), friction=config["friction"], max_substep=config["max_substep"])
    return RrrSimPlant(plant, config["Ts"], config["k_t"], config["q0"])
