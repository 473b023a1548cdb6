"""Shared by flex2's tests: the parameter reference users read (docs/parameters.md), and recordings made of
known arrays."""
import functools
from pathlib import Path

import numpy as np
import pytest

from parameter_reference import check_against_reference


@pytest.fixture
def parameter_reference():
    """check_against_reference with flex2's own rows and, after them, the rows every system's node shares."""
    return functools.partial(check_against_reference, shared=True)


def recording_of(t_ns, x, x_ref=None, ref_stamps=None, effort=None, run_info=None, diagnostics=(), design=None,
                 extra=None):
    """An arm_analysis Recording of flex2's topics as the nodes publish them: x (n, 8) on /joint_states (efforts
    `effort` (n, 4)), x_ref on /arm/reference at `ref_stamps` (default: the states' stamps); `extra`: more
    per-step topics, {topic: (type, [CDR bytes])}."""
    from arm_analysis.recording import Recording
    from arm_common.cdr import encode_joint_state, encode_trajectory
    joints = ("link1", "link2", "motor1", "motor2")
    effort = np.zeros((len(t_ns), 4)) if effort is None else effort
    raw = {"/joint_states": [encode_joint_state(int(t), joints, xk[0::2], xk[1::2], ek)
                             for t, xk, ek in zip(t_ns, x, effort)]}
    types = {"/joint_states": "sensor_msgs/msg/JointState"}
    if x_ref is not None:
        stamps = t_ns if ref_stamps is None else ref_stamps
        raw["/arm/reference"] = [encode_trajectory(int(t), joints, r[0::2], r[1::2]) for t, r in zip(stamps, x_ref)]
        types["/arm/reference"] = "trajectory_msgs/msg/JointTrajectory"
    for topic, (kind, messages) in (extra or {}).items():
        raw[topic], types[topic] = list(messages), kind
    return Recording(Path("/nowhere/run"), run_info=run_info or {}, design=design, diagnostics=list(diagnostics),
                     topic_types=types, raw=raw)


@pytest.fixture
def make_recording():
    return recording_of
