"""Each motor's own values in a `current_driver` configuration, and each motor's shaft speed from the state.

A per-motor parameter `motor_<name>` (one value per motor, in `motors` order) stands beside its scalar `<name>`,
which serves every motor while the array is empty: flex2 sets the scalars, an arm from a URDF the arrays (each
actuator's `<arm:motor>`).

The back-EMF k_b ω needs each motor's shaft speed ω [rad/s]. The state carries, per motor, the joint it turns
(`motor_joints`): an elastic actuator's rotor, whose angle is published on the link side, or the link of a rigid
transmission. Through the reduction N the shaft turns N times as fast as that joint:

    ω = N v_joint     [rad/s; v_joint in rad/s, or m/s with N in rad/m for a prismatic joint]
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arm_common.parameters import ParameterError

PER_MOTOR = ("R_a", "L_a", "k_b", "current_limit")   # each `motor_<name>` beside its scalar `<name>`


def motor_names(c: dict) -> tuple[str, ...]:
    """The motors of a `current_driver` configuration, in order."""
    return tuple(n for n in c["motors"].split(",") if n)


def per_motor(c: dict, name: str) -> np.ndarray:
    """The value of `name` for each motor: `motor_<name>` when given, else the scalar `name` for every motor.
    ParameterError (one line, naming the parameter) when the array does not hold one value per motor."""
    motors = motor_names(c)
    values = c[f"motor_{name}"]
    if not len(values):
        return np.full(len(motors), float(c[name]))
    if len(values) != len(motors):
        raise ParameterError(f"motor_{name}", list(values), f"{len(motors)} values, one per motor "
                             f"({', '.join(motors)}), or [] ({name} for every motor)")
    return np.array(values, dtype=float)


def check_motor_arrays(c: dict) -> None:
    """ParameterError for the first per-motor parameter of a validated `current_driver` configuration that does
    not hold one value per motor, whether or not its drive's mode reads it: a run refuses it before it starts."""
    for name in PER_MOTOR:
        per_motor(c, name)
    speeds_from_config(c)


@dataclass(frozen=True)
class MotorSpeeds:
    """Which state joint turns each motor, and through which reduction."""
    joints: tuple[str, ...]     # per motor: the published joint whose velocity it follows
    reductions: np.ndarray      # per motor: N (motor angle = N · joint angle)

    def of(self, velocities) -> np.ndarray:
        """ω = N v [rad/s], from the velocities of `joints`, in their order."""
        return self.reductions * np.asarray(velocities, dtype=float)

    def indices(self, names) -> list[int]:
        """Where each motor's joint sits among a state's joint `names`; ValueError naming a missing one."""
        names = list(names)
        missing = [j for j in self.joints if j not in names]
        if missing:
            raise ValueError(f"parameter 'motor_joints' names {missing[0]!r}: allowed a joint of the state "
                             f"({', '.join(names)})")
        return [names.index(j) for j in self.joints]


def speeds_from_config(c: dict) -> MotorSpeeds:
    """The motor speeds of a `current_driver` configuration: `motor_joints` ('': each motor's own name, a joint of
    the state as flex2's rotors are) and `reductions` ([]: 1 for every motor)."""
    motors = motor_names(c)
    joints = tuple(n for n in c["motor_joints"].split(",") if n) or motors
    if len(joints) != len(motors):
        raise ParameterError("motor_joints", c["motor_joints"], f"{len(motors)} joints, one per motor "
                             f"({', '.join(motors)}), or '' (the motors' own names)")
    reductions = c["reductions"]
    if len(reductions) not in (0, len(motors)):
        raise ParameterError("reductions", list(reductions), f"{len(motors)} values, one per motor "
                             f"({', '.join(motors)}), or [] (1 for every motor)")
    return MotorSpeeds(joints, np.array(reductions, dtype=float) if len(reductions) else np.ones(len(motors)))
