"""rpp in the simulator: the decoupled joint models of ``arm_rpp.model`` behind the simulator's plant protocol.

Each joint has its own motor; motor current I_j [A] becomes the joint's torque (joint 1, N·m) or force (joints 2
and 3, N) through its constant: u_j = k_t,j I_j. The source commands torques directly; k_t = 1 (the default)
makes current and torque the same numbers, so its results are unchanged. Only `zoh` mode: a current per step,
held over the step, for which ``RppPlant.step`` is exact.

/joint_states (``measured_entries``): ``joint1``..``joint3`` carry the first two states of each joint model
(position, velocity; x[1] = ẋ[0] in every model) and, as effort, the torque u_j held over the step that ended at
this state (0 at t = 0). The printed state-space models of joints 1 and 3 have two more states (x3, x4) with
ẋ3 = x4, which the source does not name; they travel as the entries ``joint1_aux`` / ``joint3_aux`` (position x3,
velocity x4, effort NaN: no actuator) so that a state feedback receives the whole state.
"""
from __future__ import annotations

import numpy as np

from arm_rpp.model import JOINT_NAMES, RppParams, RppPlant
from arm_rpp.parameters import MOTOR_NAMES, RPP_MODEL_PARAMETERS, measured_entries

RPP_SIM_PARAMETERS = RPP_MODEL_PARAMETERS


class RppSimPlant:
    """rpp as the simulator runs it: the immutable joint models, the motor constants and the period."""

    motor_names = MOTOR_NAMES
    supports_policy = False

    def __init__(self, params: RppParams, k_t, period: float):
        self.model = RppPlant(params)
        self.k_t = np.asarray(k_t, dtype=float)
        if self.k_t.shape != (len(MOTOR_NAMES),):
            raise ValueError(f"k_t must have {len(MOTOR_NAMES)} entries, got {k_t!r}")
        self.period = float(period)
        self.entries = measured_entries(self.model)
        self.joint_names = tuple(name for name, _, _ in self.entries)
        self._position = np.array([p for _, p, _ in self.entries])
        self._velocity = np.array([v for _, _, v in self.entries])

    def initial_state(self) -> np.ndarray:
        return self.model.initial_state()

    def torque(self, current) -> np.ndarray:
        return self.k_t * np.asarray(current, dtype=float)

    def step(self, x: np.ndarray, law) -> np.ndarray:
        """x after one period with the law's current held (zoh)."""
        return self.model.step(x, self.torque(law.current), self.period)

    def measure(self, x: np.ndarray, current: np.ndarray):
        """/joint_states: positions, velocities, and the torque of `current` for the joints (NaN for the aux)."""
        effort = np.full(len(self.entries), np.nan)
        effort[:len(JOINT_NAMES)] = self.torque(current)
        return x[self._position], x[self._velocity], effort


def plant_from_config(config: dict) -> RppSimPlant:
    return RppSimPlant(RppParams(model=config["model"]), config["k_t"], config["Ts"])
