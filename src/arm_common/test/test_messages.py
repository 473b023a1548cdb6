"""The labelled policy law and the reference survive their standard messages (as CDR bytes) bit for bit."""
import math

import numpy as np
import pytest

pytest.importorskip("sensor_msgs.msg")

from arm_common import cdr, messages  # noqa: E402
from arm_common.motor_law import MotorLaw  # noqa: E402

# Two links driven through springs by two motors: the state is (position, velocity) of each of the four.
JOINT_NAMES, MOTOR_NAMES = ("link1", "link2", "motor1", "motor2"), ("motor1", "motor2")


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


def test_a_state_vector_travels_as_position_and_velocity_per_joint_and_reads_back_by_name():
    x = np.array([1.0, -1.0, 2.0, -2.0, 3.0, -3.0, 4.0, -4.0])
    msg = cdr.joint_state_reader()(messages.state_message(9, JOINT_NAMES, x, effort=[0.5] * 4))
    assert msg.position.tolist() == [1.0, 2.0, 3.0, 4.0] and msg.velocity.tolist() == [-1.0, -2.0, -3.0, -4.0]
    assert msg.effort.tolist() == [0.5] * 4 and msg.stamp_ns == 9
    assert messages.state_vector(msg, ("motor2", "link1")).tolist() == [4.0, -4.0, 1.0, -1.0]
    assert messages.currents(msg, ("motor2", "link2")).tolist() == [0.5, 0.5]


def test_the_currents_are_the_efforts_of_the_motors_named():
    msg = cdr.joint_state_reader()(messages.joint_state(1, ("m2", "m1", "x"), effort=[2.0, 1.0, 9.0]))
    assert messages.currents(msg, ("m1", "m2")).tolist() == [1.0, 2.0]
    with pytest.raises(KeyError, match="m3"):
        messages.currents(msg, ("m1", "m3"))


def test_the_lookup_rows_are_shared_and_read_only():
    rows = messages._rows(("a", "b", "c"), ("c", "a"))
    assert rows.tolist() == [2, 0] and not rows.flags.writeable
    assert messages._rows(("a", "b", "c"), ("c", "a")) is rows


def test_a_reference_carries_its_positions_velocities_accelerations_and_a_planned_effort():
    x_ref, rate = np.array([1.0, 2.0, 3.0, 4.0]), np.array([2.0, 5.0, 4.0, 6.0])
    ref = cdr.trajectory_reader()(messages.reference_message(3, ("q1", "q2"), x_ref, rate, effort=[7.0, 8.0]))
    assert ref.positions.tolist() == [1.0, 3.0] and ref.velocities.tolist() == [2.0, 4.0]
    assert ref.accelerations.tolist() == [5.0, 6.0] and ref.effort.tolist() == [7.0, 8.0]
    back, back_rate = messages.reference_vectors(ref, ("q2", "q1"))
    assert back.tolist() == [3.0, 4.0, 1.0, 2.0] and back_rate.tolist() == [4.0, 6.0, 2.0, 5.0]


def test_the_labels_of_a_policy_law_and_its_flags():
    law = MotorLaw(current=np.array([1.0]), gain=np.array([[2.0, 3.0, 4.0, 5.0]]), reference=np.array([6.0, 7.0, 8.0, 9.0]),
                   reference_rate=np.array([7.0, 10.0, 9.0, 11.0]), current_limit=12.0)
    msg = cdr.joint_state_reader()(messages.law_message(4, ("a", "b"), ("m",), law, flags=("watchdog/x",)))
    assert msg.name == ("ref/a", "ref/b", "gain/m/a", "gain/m/b", "current/m", "watchdog/x")
    assert msg.position.tolist() == [6.0, 8.0, 2.0, 4.0, 12.0, 0.0]     # reference, position gains, limit
    assert msg.velocity.tolist() == [7.0, 9.0, 3.0, 5.0, 0.0, 0.0]      # its velocity, velocity gains
    assert msg.effort.tolist() == [10.0, 11.0, 0.0, 0.0, 1.0, 0.0]      # its acceleration, the held current
    back = messages.law_from_message(msg, ("a", "b"), ("m",))
    assert back.gain.tolist() == [[2.0, 3.0, 4.0, 5.0]] and back.reference_rate.tolist() == [7.0, 10.0, 9.0, 11.0]


def test_a_zoh_laws_labels_are_the_currents_alone():
    msg = cdr.joint_state_reader()(messages.law_message(4, ("a",), ("m1", "m2"), MotorLaw(current=np.array([1.0, 2.0]),
                                                                                        current_limit=3.0)))
    assert msg.name == ("current/m1", "current/m2") and msg.effort.tolist() == [1.0, 2.0]
    assert msg.position.tolist() == [3.0, 3.0] and msg.velocity.tolist() == [0.0, 0.0]


def test_the_limit_read_back_is_the_smallest_of_the_motors_and_a_nan_one_stays_nan():
    names = ("current/m1", "current/m2")
    read = cdr.joint_state_reader()
    law = messages.law_from_message(read(messages.joint_state(1, names, [5.0, 3.0], [0.0, 0.0], [1.0, 2.0])),
                                    ("a",), ("m1", "m2"))
    assert law.current_limit == 3.0 and law.gain is None and law.current.tolist() == [1.0, 2.0]
    nan = messages.law_from_message(read(messages.joint_state(1, names, [5.0, math.nan], [0.0, 0.0], [1.0, 2.0])),
                                    ("a",), ("m1", "m2"))
    assert math.isnan(nan.current_limit)
    none = messages.law_from_message(read(messages.joint_state(1, ("x",), [1.0], [0.0], [0.0])), ("a",), ())
    assert none.current_limit == math.inf and none.current.size == 0


def test_a_law_whose_arrays_do_not_have_one_entry_per_name_is_an_index_error():
    read = cdr.joint_state_reader()
    short = read(messages.joint_state(1, ("current/m1", "current/m2"), [1.0, 1.0], [0.0, 0.0], [1.0]))
    with pytest.raises(IndexError) as err:
        messages.law_from_message(short, ("a",), ("m1", "m2"))
    assert str(err.value) == "effort has 1 entries for 2 names"
    no_velocity = read(messages.joint_state(1, ("current/m1",), [1.0], [], [1.0]))
    with pytest.raises(IndexError, match="^velocity has 0 entries for 1 names$"):
        messages.law_from_message(no_velocity, ("a",), ("m1",))
