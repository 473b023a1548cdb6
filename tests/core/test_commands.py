"""The motor command on the wire (arm_common.commands): what the driver writes is what the sim reads."""
import numpy as np

from arm_common import cdr, commands
from arm_common.motor_law import MotorLaw

read = cdr.joint_state_reader()
JOINTS, MOTORS = ("link1", "link2", "motor1", "motor2"), ("motor1", "motor2")


def test_the_command_topic_of_each_mode():
    assert commands.command_topic("policy") == "/arm/motor_command"
    assert commands.command_topic("zoh") == "/arm/motor_current"


def test_a_zoh_command_carries_its_currents_and_the_watchdogs_flags():
    law = MotorLaw(current=np.array([1.5, -2.0]))
    msg = read(commands.command_message(7, False, JOINTS, MOTORS, law, commands.watchdog_flags(["lqr_pid"])))
    assert msg.stamp_ns == 7 and msg.name == ("motor1", "motor2", "watchdog/lqr_pid")
    assert np.array_equal(commands.read_law(msg, False, JOINTS, MOTORS).current, law.current)
    assert commands.flagged_nodes(msg.name) == ("lqr_pid",)


def test_a_policy_command_is_the_labelled_law_read_back_exactly():
    rng = np.random.default_rng(3)
    law = MotorLaw(current=rng.normal(size=2), gain=rng.normal(size=(2, 8)), reference=rng.normal(size=8),
                   reference_rate=rng.normal(size=8), current_limit=25.0)
    msg = read(commands.command_message(0, True, JOINTS, MOTORS, law))
    back = commands.read_law(msg, True, JOINTS, MOTORS)
    assert np.array_equal(back.current, law.current) and np.array_equal(back.gain, law.gain)
    assert np.array_equal(back.reference, law.reference) and back.current_limit == 25.0
    # The rate of a position is the velocity of the reference: only the accelerations travel on their own.
    assert np.array_equal(back.reference_rate[1::2], law.reference_rate[1::2])
    assert commands.flagged_nodes(msg.name) == ()
