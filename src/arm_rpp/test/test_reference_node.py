"""arm_rpp.reference_node: `rpp_reference` built in-process sends the step reference one step ahead of /clock."""
import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from builtin_interfaces.msg import Time  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from arm_rpp.reference_node import RppReferenceNode  # noqa: E402


def clock(t_ns):
    return Clock(clock=Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000))


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_the_step_is_sent_for_the_next_step_and_at_the_first_for_this_one_too(ros):
    ros.start(RppReferenceNode, step=7.5, Ts=0.002)
    got = ros.recorder(JointTrajectory, "/arm/reference")
    pub = ros.publisher(Clock, "/clock")
    ros.matched(pub)
    pub.publish(clock(0))
    pub.publish(clock(2_000_000))
    ros.spin_until(lambda: len(got) == 3, what="three references")
    assert [stamp_ns(m) for m in got] == [0, 2_000_000, 4_000_000]
    for msg in got:
        assert list(msg.joint_names) == ["joint1", "joint2", "joint3"]
        point = msg.points[0]
        assert list(point.positions) == [7.5] * 3
        assert list(point.velocities) == [0.0] * 3 and list(point.accelerations) == [0.0] * 3
        assert np.size(point.effort) == 0
