"""The motor command on the wire, as the driver writes it and the simulator reads it (no ROS here).

`policy`: the labelled law of `arm_common.messages` on /arm/motor_command; `zoh`: one current per motor
(JointState effort) on /arm/motor_current. The driver's safe command carries one extra ``watchdog/<node>``
entry per silent node (zero values): the simulator applies that command and ends the run naming them.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from arm_common import messages
from arm_common.cdr import JointStateData
from arm_common.motor_law import MotorLaw

WATCHDOG_PREFIX = "watchdog/"


def command_topic(command: str) -> str:
    return "/arm/motor_command" if command == "policy" else "/arm/motor_current"


def watchdog_flags(nodes) -> list[str]:
    """The flag entries of a safe command sent because `nodes` went silent."""
    return [f"{WATCHDOG_PREFIX}{n}" for n in nodes]


@lru_cache(maxsize=64)
def flagged_nodes(names: tuple[str, ...]) -> tuple[str, ...]:
    """The nodes a command's ``watchdog/<node>`` entries name (empty: an ordinary command). Cached: the sim
    asks at every step, and a run's commands have one or two name orders."""
    return tuple(n.split("/", 1)[1] for n in names if n.startswith(WATCHDOG_PREFIX))


def command_message(stamp: int, policy: bool, joints, motors, law: MotorLaw, flags=()) -> bytes:
    """The command of a step: the labelled law (policy) or the currents (zoh), and any flag entries."""
    if policy:
        return messages.law_message(stamp, joints, motors, law, flags)
    effort = np.concatenate([law.current, np.zeros(len(flags))])
    return messages.joint_state(stamp, tuple(motors) + tuple(flags), effort=effort)


def read_law(msg: JointStateData, policy: bool, joints, motors) -> MotorLaw:
    """A command's (or the controller's feedback's) law; KeyError/IndexError when an entry is missing."""
    if policy:
        return messages.law_from_message(msg, joints, motors)
    return MotorLaw(current=messages.currents(msg, motors))
