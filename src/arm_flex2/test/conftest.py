"""Shared by flex2's tests: the parameter reference users read (docs/parameters.md), and recordings made of
known arrays."""
from pathlib import Path

import numpy as np
import pytest

from parameter_reference import LIVE, REFERENCE, _value, expected_range, parse_rows, section_of_reference


def check_against_reference(schema, rows: str, section: str) -> None:
    """Every Param of `schema` is its row of the parameter reference: type, default, unit, bounds, choices,
    length, whether +inf is allowed, whether it is live, and its description. `rows` are the reference's rows,
    copied into the test from docs/parameters.md's `section` (and checked against the file where the checkout
    has it: the mutation runner's copy holds src/ and tests/ alone)."""
    if REFERENCE.is_file():   # flex2's own rows, after the rows every system's node shares
        published = section_of_reference(section) + section_of_reference("shared: " + section.split(": ")[1])
        assert all(line in published for line in rows.strip().splitlines()), f"not docs/parameters.md's {section}"
    parsed = parse_rows(rows)
    assert set(parsed) >= {p.name for p in schema}
    for p in schema:
        kind, default, unit, bounds, description = parsed[p.name]
        assert kind == p.type, p.name
        value = _value(default.strip("`"))
        assert value == p.default, p.name
        assert type(value) is type(p.default) or p.type in ("float", "float_array"), p.name
        assert unit == p.unit, p.name
        assert {k: getattr(p, k) for k in ("min", "max", "choices", "length", "allow_inf")} == expected_range(bounds), \
            p.name
        assert p.live == description.endswith(LIVE), p.name
        assert description.removesuffix(LIVE) == p.description, p.name


@pytest.fixture
def parameter_reference():
    return check_against_reference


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
