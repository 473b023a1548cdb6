"""The labelled policy law and the reference survive their standard messages (as CDR bytes) bit for bit."""
import math

import numpy as np
import pytest

pytest.importorskip("sensor_msgs.msg")

from arm_common import cdr, messages  # noqa: E402
from arm_common.motor_law import MotorLaw  # noqa: E402
from arm_models.flex2.model import JOINT_NAMES, MOTOR_NAMES  # noqa: E402


def test_policy_law_round_trip():
    rng = np.random.default_rng(3)
    law = MotorLaw(current=rng.normal(size=2), gain=rng.normal(size=(2, 8)), reference=rng.normal(size=8),
                   reference_rate=np.zeros(8), current_limit=math.inf)
    rate = np.zeros(8)
    rate[0::2] = law.reference[1::2]         # the rate of a position is its velocity
    rate[1::2] = rng.normal(size=4)
    law = MotorLaw(law.current, law.gain, law.reference, rate, 42.0)
    msg = cdr.joint_state_reader()(messages.law_message(123, JOINT_NAMES, MOTOR_NAMES, law))
    assert msg.stamp_ns == 123
    assert "gain/motor1/link2" in msg.name and "current/motor2" in msg.name
    back = messages.law_from_message(msg, JOINT_NAMES, MOTOR_NAMES)
    for field in ("current", "gain", "reference", "reference_rate"):
        assert np.array_equal(getattr(back, field), getattr(law, field))
    assert back.current_limit == 42.0


def test_zoh_law_has_no_gain_and_reference_round_trip():
    msg = cdr.joint_state_reader()(messages.law_message(5, JOINT_NAMES, MOTOR_NAMES, MotorLaw(current=np.array([1.0, 2.0]))))
    back = messages.law_from_message(msg, JOINT_NAMES, MOTOR_NAMES)
    assert back.gain is None and np.array_equal(back.current, [1.0, 2.0]) and back.current_limit == math.inf
    x = np.arange(8.0)
    rate = np.zeros(8)
    rate[0::2], rate[1::2] = x[1::2], [9.0, 8.0, 7.0, 6.0]
    ref = cdr.trajectory_reader()(messages.reference_message(7, JOINT_NAMES, x, rate))
    x_back, rate_back = messages.reference_vectors(ref, JOINT_NAMES)
    assert np.array_equal(x_back, x) and np.array_equal(rate_back, rate)


def test_a_missing_labelled_entry_is_a_key_error():
    msg = cdr.joint_state_reader()(messages.joint_state(1, ["current/motor1"], [1.0], [0.0], [2.0]))
    with pytest.raises(KeyError):
        messages.law_from_message(msg, JOINT_NAMES, MOTOR_NAMES)
    with pytest.raises(KeyError):
        messages.state_vector(msg, JOINT_NAMES)
