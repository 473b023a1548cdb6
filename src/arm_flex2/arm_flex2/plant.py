"""flex2 as the simulator runs it: the model of `arm_flex2.model` and its stiff exponential stepper."""
from __future__ import annotations

from functools import partial

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_common.parameters import Param
from arm_flex2 import equations
from arm_flex2.model import (JACOBIAN_EPS, JOINT_NAMES, MOTOR_NAMES, Flex2Params, derivative_function,
                                    input_matrix)
from arm_flex2.parameters import FLEX2_MODEL_PARAMETERS
from arm_sim.stiff_step import ExponentialStepper


FLEX2_SIM_PARAMETERS = FLEX2_MODEL_PARAMETERS + (
    Param("substeps", "int", 10, "exponential-Euler sub-steps per control period", min=1, max=10000),
)


class Flex2Plant:
    """flex2 as the simulator runs it: the immutable model plus its stiff stepper (state lives outside)."""

    joint_names = JOINT_NAMES
    motor_names = MOTOR_NAMES
    supports_policy = True

    def __init__(self, params: Flex2Params, period: float, substeps: int):
        self.params = params
        self.period = period
        self.stepper = self._stepper(substeps)
        # The compiled code loads from numba's cache (or compiles: seconds, on a cold cache) at its first call:
        # a throwaway stepper makes those calls now, for each kind of law, rather than a run's first steps.
        scratch, zero = self._stepper(substeps), np.zeros(8)
        for law in (MotorLaw(current=np.zeros(2)),
                    MotorLaw(current=np.zeros(2), gain=np.zeros((2, 8)), reference=zero, reference_rate=zero),
                    MotorLaw(current=np.zeros(2), gain=np.zeros((2, 8)), reference=zero, reference_rate=zero + 1)):
            scratch.step(zero, law)

    def _stepper(self, substeps: int) -> ExponentialStepper:
        from arm_flex2 import kernel   # numba's import (~0.3 s) where a plant runs, not where its schema is read
        c = equations.constants(self.params)
        return ExponentialStepper(derivative_function(self.params), lambda x: kernel.jacobian(c, x, JACOBIAN_EPS),
                                  input_matrix(self.params), self.period, substeps,
                                  kernel=partial(kernel.step, c, JACOBIAN_EPS))

    def initial_state(self) -> np.ndarray:
        return np.zeros(8)  # Table 2: x(0) = 0

    def statistics(self) -> dict:
        return {"jacobian_updates": self.stepper.jacobian_updates}

    def step(self, x: np.ndarray, law) -> np.ndarray:
        return self.stepper.step(x, law)

    def measure(self, x: np.ndarray, current: np.ndarray):
        """/joint_states: positions, velocities, and as effort the spring torque on each link and the motor
        torque k_t U on each motor [N·m]."""
        p = self.params
        th1, dth1, th2, dth2, thM1, dthM1, thM2, dthM2 = x.tolist()
        U1, U2 = np.asarray(current, dtype=float).tolist()
        # On scalars: the same doubles as the 2-vector expression, without its six small numpy calls a step.
        tau_s1 = p.b_s * (dthM1 - dth1) + p.k_s * (thM1 - th1)
        tau_s2 = p.b_s * (dthM2 - dth2) + p.k_s * (thM2 - th2)
        effort = np.array([tau_s1, tau_s2, p.k_t * U1, p.k_t * U2])
        return x[0::2], x[1::2], effort


def plant_from_config(config: dict) -> Flex2Plant:
    return Flex2Plant(Flex2Params.from_config(config), config["Ts"], config["substeps"])
