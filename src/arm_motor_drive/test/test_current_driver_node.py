"""The `current_driver` node (arm_motor_drive.current_driver_node) in this process with rclpy: the probe sends
each step's state, feedback and feedforward over DDS as the sim and the controllers do, and reads the command,
/arm/drive and /diagnostics the node answers with."""
import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from arm_common import cdr, messages  # noqa: E402
from arm_common.motor_law import MotorLaw  # noqa: E402
from arm_common.node_runtime import NodeStartError  # noqa: E402
from arm_motor_drive.electrical import PERIOD_QUANTITIES, drive_from_config  # noqa: E402

STORE = get_typestore(Stores.ROS2_JAZZY)
read = cdr.joint_state_reader()
MS = 1_000_000
JOINTS, MOTORS = ("link1", "link2", "motor1", "motor2"), ("motor1", "motor2")


def driver_node(context, **params):
    from arm_motor_drive.current_driver_node import CurrentDriverNode
    values = {"command": "zoh", **params}
    return CurrentDriverNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])


class Drive:
    """The probe as the sim and the controllers around the driver."""

    def __init__(self, probe, topic="/arm/motor_current"):
        self.probe, self.topic = probe, topic
        probe.listen(JointState, topic)
        probe.listen(DiagnosticArray, "/diagnostics")

    def state(self, stamp, velocity=(0.0, 0.0, 3.0, -2.0)):
        self.probe.publish(JointState, "/joint_states", messages.joint_state(stamp, JOINTS, np.zeros(4), velocity))

    def feedback(self, stamp, currents, names=MOTORS):
        self.probe.publish(JointState, "/arm/current/feedback", messages.joint_state(stamp, names, effort=currents))

    def feedforward(self, stamp, currents):
        self.probe.publish(JointState, "/arm/current/feedforward", messages.joint_state(stamp, MOTORS, effort=currents))

    def commands(self, count):
        got = self.probe.got[self.topic]
        self.probe.spin_until(lambda: len(got) >= count, what=f"{count} commands")
        return [read(raw) for raw in got]

    def statuses(self, count):
        got = self.probe.got["/diagnostics"]
        self.probe.spin_until(lambda: len(got) >= count, what=f"{count} statuses")
        return [STORE.deserialize_cdr(raw, "diagnostic_msgs/msg/DiagnosticArray").status[0] for raw in got]


def values_of(status):
    return {kv.key: kv.value for kv in status.values}


def test_a_step_is_answered_once_state_feedback_and_feedforward_of_its_stamp_are_in(ros_context, probe_for):
    drive = Drive(probe_for(driver_node(ros_context, use_feedforward=True)))
    drive.feedforward(5 * MS, [0.5, -1.0])
    drive.feedback(5 * MS, [1.0, 2.0])
    drive.probe.spin_for(0.1)
    assert drive.probe.got["/arm/motor_current"] == []           # the state of the step is still missing
    drive.state(5 * MS)
    (command,) = drive.commands(1)
    assert (command.stamp_ns, command.name, command.effort.tolist()) == (5 * MS, MOTORS, [1.5, 1.0])


def test_without_feedforward_the_feedback_alone_is_limited_and_sent(ros_context, probe_for):
    drive = Drive(probe_for(driver_node(ros_context, use_feedforward=False, current_limit=1.5)))
    drive.state(0)
    drive.feedback(0, [1.0, 7.0])
    (command,) = drive.commands(1)
    assert command.effort.tolist() == [1.0, 1.5]


def test_a_re_sent_state_gets_the_cached_command_again(ros_context, probe_for):
    node = driver_node(ros_context, use_feedforward=False)
    drive = Drive(probe_for(node))
    drive.state(0)
    drive.feedback(0, [1.0, 2.0])
    drive.commands(1)
    drive.state(0)
    first, again = drive.commands(2)
    assert again.stamp_ns == 0 and again.effort.tolist() == first.effort.tolist() == [1.0, 2.0]
    assert node.driver.steps == 1


def test_in_policy_the_labelled_law_goes_on_with_the_drives_limit(ros_context, probe_for):
    drive = Drive(probe_for(driver_node(ros_context, command="policy", use_feedforward=True, current_limit=20.0)),
                  topic="/arm/motor_command")
    reference, rate = np.linspace(0.0, 0.7, 8), np.zeros(8)
    rate[0::2] = reference[1::2]                       # on the wire, a position's rate is its reference velocity
    law = MotorLaw(current=np.array([1.0, 1.0]), gain=np.arange(16.0).reshape(2, 8), reference=reference,
                   reference_rate=rate)
    drive.probe.publish(JointState, "/arm/current/feedback", messages.law_message(3 * MS, JOINTS, MOTORS, law))
    drive.feedforward(3 * MS, [2.0, 3.0])
    drive.state(3 * MS)
    (command,) = drive.commands(1)
    sent = messages.law_from_message(command, JOINTS, MOTORS)
    assert command.stamp_ns == 3 * MS and sent.current.tolist() == [3.0, 4.0] and sent.current_limit == 20.0
    assert np.array_equal(sent.gain, law.gain) and np.array_equal(sent.reference, law.reference)


def test_a_malformed_feedback_is_counted_rejected_and_said_at_once(ros_context, probe_for):
    node = driver_node(ros_context, use_feedforward=False, on_reject="hold")
    drive = Drive(probe_for(node))
    drive.state(0)
    drive.feedback(0, [1.0, 2.0])
    drive.state(1 * MS)
    drive.feedback(1 * MS, [5.0], names=("motor1",))                # motor2 missing
    good, held = drive.commands(2)
    assert held.stamp_ns == 1 * MS and held.effort.tolist() == good.effort.tolist() == [1.0, 2.0]
    (status,) = drive.statuses(1)
    assert status.level == 1 and status.name == "current_driver" and status.hardware_id == "arm_motor_drive"
    assert status.message == "feedback.current has a non-finite value [nan, nan]"
    assert values_of(status)["malformed"] == "1" and values_of(status)["rejected"] == "1"
    assert values_of(status)["steps"] == "2"


def test_every_n_steps_the_counts_go_out_as_ok(ros_context, probe_for):
    drive = Drive(probe_for(driver_node(ros_context, use_feedforward=False, diagnostics_every=2, current_limit=1.0)))
    for k in range(4):
        drive.state(k * MS)
        drive.feedback(k * MS, [2.0, 0.0])
    drive.commands(4)
    statuses = drive.statuses(2)
    assert [(s.level, s.message) for s in statuses] == [(0, "ok"), (0, "ok")]
    assert [values_of(s)["steps"] for s in statuses] == ["2", "4"] and values_of(statuses[1])["saturated"] == "4"
    diag = STORE.deserialize_cdr(drive.probe.got["/diagnostics"][1], "diagnostic_msgs/msg/DiagnosticArray")
    assert (diag.header.stamp.sec, diag.header.stamp.nanosec) == (0, 3 * MS)    # stamped with its step


def test_a_silent_feedback_trips_the_watchdog_the_safe_command_names_its_node(ros_context, probe_for):
    node = driver_node(ros_context, use_feedforward=False, watchdog_s=0.05, watchdog_command="hold")
    drive = Drive(probe_for(node))
    drive.state(0)
    drive.feedback(0, [1.0, -1.0])
    drive.commands(1)
    drive.state(10 * MS)                                           # and no feedback for it
    _, safe = drive.commands(2)
    assert safe.stamp_ns == 10 * MS and safe.name == MOTORS + ("watchdog/probe",)
    assert safe.effort.tolist() == [1.0, -1.0, 0.0]                # the held current, and the flag
    (status,) = drive.statuses(1)
    assert status.level == 2 and status.message.startswith("watchdog: no feedback for t=0.010000 s within 0.05 s "
                                                           "(silent: probe); safe command sent from t=0.010000 s")
    drive.state(20 * MS)                                           # latched: answered at once, flagged
    assert drive.commands(3)[2].name == MOTORS + ("watchdog/probe",) and values_of(status)["watchdog"] == "1"


def test_an_electrical_drive_sends_the_armatures_mean_current_and_its_figures(ros_context, probe_for):
    node = driver_node(ros_context, use_feedforward=False, mode="electrical")
    drive = Drive(probe_for(node))
    drive.probe.listen(JointState, "/arm/drive")
    drive.state(0, velocity=(0.0, 0.0, 3.0, -2.0))
    drive.feedback(0, [10.0, -4.0])
    (command,) = drive.commands(1)
    drive.probe.spin_until(lambda: drive.probe.got["/arm/drive"], what="/arm/drive")
    reference = drive_from_config(node.cfg).run(np.array([10.0, -4.0]), np.array([3.0, -2.0]))
    assert np.array_equal(command.effort, reference.i_mean)
    figures = read(drive.probe.got["/arm/drive"][0])
    assert figures.stamp_ns == 0 and figures.name == tuple(f"{q}/{m}" for q in PERIOD_QUANTITIES for m in MOTORS)
    assert np.array_equal(figures.effort, np.concatenate([getattr(reference, q) for q in PERIOD_QUANTITIES]))


def test_an_electrical_drive_turns_each_motor_at_its_joints_velocity_times_its_reduction(ros_context, probe_for):
    """Motor 1 behind a rigid transmission of N = 50 on link1 (v = 0.2 rad/s: ω = 10 rad/s), motor 2 on the rotor
    motor2 (v = −2 rad/s, N = 1): the back-EMF is that of ω = (10, −2)."""
    node = driver_node(ros_context, use_feedforward=False, mode="electrical", motor_joints="link1,motor2",
                       reductions=[50.0, 1.0])
    drive = Drive(probe_for(node))
    drive.state(0, velocity=(0.2, 0.0, 3.0, -2.0))
    drive.feedback(0, [10.0, -4.0])
    (command,) = drive.commands(1)
    reference = drive_from_config(node.cfg).run(np.array([10.0, -4.0]), np.array([50.0 * 0.2, -2.0]))
    assert np.array_equal(command.effort, reference.i_mean)


def test_a_live_limit_holds_from_the_next_step(ros_context, probe_for):
    node = driver_node(ros_context, use_feedforward=False)
    drive = Drive(probe_for(node))
    drive.state(0)
    drive.feedback(0, [3.0, -3.0])
    drive.commands(1)
    assert node.set_parameters([Parameter("current_limit", value=2.0)])[0].successful
    drive.state(1 * MS)
    drive.feedback(1 * MS, [3.0, -3.0])
    first, second = drive.commands(2)
    assert first.effort.tolist() == [3.0, -3.0] and second.effort.tolist() == [2.0, -2.0]
    refused = node.set_parameters([Parameter("mode", value="electrical")])[0]
    assert not refused.successful and "read-only" in refused.reason


def test_closing_after_a_step_publishes_the_final_counts(ros_context, probe_for):
    node = driver_node(ros_context, use_feedforward=False)
    drive = Drive(probe_for(node))
    drive.state(7 * MS)
    drive.feedback(7 * MS, [1.0, 1.0])
    drive.commands(1)
    node.close(ack_timeout_s=0.5)
    (status,) = drive.statuses(1)
    assert (status.level, status.message, values_of(status)["steps"]) == (0, "final counts", "1")


def test_an_electrical_drive_with_the_policy_law_stops_the_node_before_it_starts(ros_context):
    with pytest.raises(NodeStartError) as err:
        driver_node(ros_context, command="policy", mode="electrical")
    assert str(err.value).startswith("current_driver: parameter 'mode' = 'electrical' is invalid with "
                                     "command='policy'") and err.value.exit_code == 2
