"""The motor command on the wire (arm_common.motor_command): what the driver writes is what the sim reads."""
import numpy as np

from arm_common import cdr, motor_command
from arm_common.motor_law import MotorLaw

read = cdr.joint_state_reader()
JOINTS, MOTORS = ("link1", "link2", "motor1", "motor2"), ("motor1", "motor2")


def test_the_command_topic_of_each_mode():
    assert motor_command.command_topic("policy") == "/arm/motor_command"
    assert motor_command.command_topic("zoh") == "/arm/motor_current"


def test_a_zoh_command_carries_its_currents_and_the_watchdogs_flags():
    law = MotorLaw(current=np.array([1.5, -2.0]))
    msg = read(motor_command.command_message(7, False, JOINTS, MOTORS, law, motor_command.watchdog_flags(["lqr_pid"])))
    assert msg.stamp_ns == 7 and msg.name == ("motor1", "motor2", "watchdog/lqr_pid")
    assert np.array_equal(motor_command.read_law(msg, False, JOINTS, MOTORS).current, law.current)
    assert motor_command.flagged_nodes(msg.name) == ("lqr_pid",)


def test_a_policy_command_is_the_labelled_law_read_back_exactly():
    rng = np.random.default_rng(3)
    law = MotorLaw(current=rng.normal(size=2), gain=rng.normal(size=(2, 8)), reference=rng.normal(size=8),
                   reference_rate=rng.normal(size=8), current_limit=25.0)
    msg = read(motor_command.command_message(0, True, JOINTS, MOTORS, law))
    back = motor_command.read_law(msg, True, JOINTS, MOTORS)
    assert np.array_equal(back.current, law.current) and np.array_equal(back.gain, law.gain)
    assert np.array_equal(back.reference, law.reference) and back.current_limit == 25.0
    # The rate of a position is the velocity of the reference: only the accelerations travel on their own.
    assert np.array_equal(back.reference_rate[1::2], law.reference_rate[1::2])
    assert motor_command.flagged_nodes(msg.name) == ()


def test_a_policy_command_carries_the_flags_too_with_zero_values():
    law = MotorLaw(current=np.array([1.0, 2.0]), gain=np.ones((2, 8)), reference=np.zeros(8),
                   reference_rate=np.zeros(8))
    msg = read(motor_command.command_message(3, True, JOINTS, MOTORS, law, motor_command.watchdog_flags(["a", "b"])))
    assert msg.name[-2:] == ("watchdog/a", "watchdog/b") and motor_command.flagged_nodes(msg.name) == ("a", "b")
    assert msg.effort[-2:].tolist() == [0.0, 0.0] and msg.position[-2:].tolist() == [0.0, 0.0]


def test_a_zoh_commands_flags_carry_zero_current():
    msg = read(motor_command.command_message(3, False, JOINTS, MOTORS, MotorLaw(current=np.array([1.0, 2.0])),
                                             motor_command.watchdog_flags(["x", "y"])))
    assert msg.effort.tolist() == [1.0, 2.0, 0.0, 0.0] and msg.position.size == 0


def test_only_a_name_that_starts_with_the_prefix_is_a_flag():
    assert motor_command.watchdog_flags([]) == [] and motor_command.flagged_nodes(()) == ()
    assert motor_command.flagged_nodes(("motor1", "x/watchdog/y", "watchdog/a/b")) == ("a/b",)


def test_a_command_without_a_motors_entry_is_a_key_error():
    import pytest
    msg = read(motor_command.command_message(0, False, JOINTS, ("motor1",), MotorLaw(current=np.array([1.0]))))
    with pytest.raises(KeyError):
        motor_command.read_law(msg, False, JOINTS, MOTORS)
    with pytest.raises(KeyError):
        motor_command.read_law(msg, True, JOINTS, MOTORS)
