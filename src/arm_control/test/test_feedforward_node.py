"""The generic `feedforward` node (arm_control.feedforward_node) in this process with rclpy: each
/arm/reference answered with the arm's feedforward current of its stamp, over real DDS messages."""
import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from arm_common import cdr, messages  # noqa: E402
from arm_common.node_runtime import NodeStartError  # noqa: E402

read = cdr.joint_state_reader()


def feedforward_node(context, **params):
    from arm_control.feedforward_node import FeedforwardNode
    return FeedforwardNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


def answers(probe, *references):
    probe.listen(JointState, "/arm/current/feedforward")
    for raw in references:
        probe.publish(JointTrajectory, "/arm/reference", raw)
    probe.spin_until(lambda: len(probe.got["/arm/current/feedforward"]) == len(references), what="the answers")
    return [read(raw) for raw in probe.got["/arm/current/feedforward"]]


def test_a_toy_arm_gets_its_designs_current_of_each_references_stamp(ros_context, probe_for, toy_arm):
    probe = probe_for(feedforward_node(ros_context, system="toy", bias=0.25))
    got = answers(probe, messages.reference_message(7, ("q",), [1.5, 0.0], [0.0, 0.0]),
                  messages.reference_message(9, ("q",), [-4.0, 1.0], [1.0, 0.0]))
    assert [(a.stamp_ns, a.name, a.effort.tolist()) for a in got] == [(7, ("m",), [0.375]), (9, ("m",), [-1.0])]


def test_flex2s_feedforward_by_default_read_by_joint_name(ros_context, probe_for):
    node = feedforward_node(ros_context)
    probe = probe_for(node)
    from arm_flex2.control import CONTROL
    # the set point (0.9, 1.2) at rest, sent in another joint order than the state's
    sent = messages.reference_message(5, ("motor2", "link1", "motor1", "link2"),
                                      [1.2, 0.0, 0.9, 0.0, 0.9, 0.0, 1.2, 0.0], np.zeros(8))
    (got,) = answers(probe, sent)
    x_ref = np.array([0.9, 0.0, 1.2, 0.0, 0.9, 0.0, 1.2, 0.0])
    assert node.cfg["system"] == "flex2" and got.name == ("motor1", "motor2") and got.stamp_ns == 5
    assert np.array_equal(got.effort, CONTROL.feedforward(node.cfg)(x_ref)) and np.all(got.effort != 0.0)


def test_an_unknown_arm_stops_the_node_before_it_starts(ros_context):
    with pytest.raises(NodeStartError, match=r"^feedforward: parameter 'system' = 'no_such_arm' is invalid: "):
        feedforward_node(ros_context, system="no_such_arm")
