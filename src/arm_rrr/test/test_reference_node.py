"""arm_rrr.reference_node: `rrr_reference` built in-process answers each /clock t_k with sample k of the trajectory
it planned from its parameters, and refuses to start on a plan it cannot hand out."""
import math

import numpy as np
import pytest

from arm_common.node_runtime import NodeStartError
from arm_rrr.model import RrrParams, orientation_range
from arm_rrr.planning.planner import plan

rclpy = pytest.importorskip("rclpy")
from builtin_interfaces.msg import Time  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from arm_rrr.reference_node import RrrReferenceNode  # noqa: E402

LATER = [math.radians(a) for a in (60.0, 45.0, 22.5, 18.0)]


def clock(t_ns):
    return Clock(clock=Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000))


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_each_clock_step_gets_its_own_planned_sample(ros):
    ros.start(RrrReferenceNode, method="local_weighted", mass_matrix="published", k=0.25, alpha_1a=0.1,
              duration=0.01)
    expected = plan("local_weighted", 0.25, 0.1, LATER, RrrParams(mass_matrix="published"), duration=0.01)
    got = ros.recorder(JointTrajectory, "/arm/reference")
    pub = ros.publisher(Clock, "/clock")
    ros.matched(pub)
    times = [0, 5_000_000, 10_000_000, 3_000_000_000]     # the last after the end: the last sample
    for t in times:
        pub.publish(clock(t))
    ros.spin_until(lambda: len(got) == len(times), what="a reference per /clock")
    assert [stamp_ns(m) for m in got] == times
    for msg, i in zip(got, (0, 5, 10, 10)):
        assert list(msg.joint_names) == ["joint1", "joint2", "joint3"] and len(msg.points) == 1
        point = msg.points[0]
        np.testing.assert_array_equal(point.positions, expected.q[i])
        np.testing.assert_array_equal(point.velocities, expected.qd[i])
        np.testing.assert_array_equal(point.accelerations, expected.qdd[i])
        np.testing.assert_array_equal(point.effort, expected.tau[i])


def test_a_square_method_plans_through_the_later_vertices(ros):
    later = [math.radians(a) for a in (50.0, 40.0, 20.0, 10.0)]
    ros.start(RrrReferenceNode, method="nonredundant", alpha_1a=0.2, later_alphas=later, duration=0.01)
    expected = plan("nonredundant", 0.0, 0.2, later, duration=0.01)
    got = ros.recorder(JointTrajectory, "/arm/reference")
    pub = ros.publisher(Clock, "/clock")
    ros.matched(pub)
    pub.publish(clock(7_000_000))
    ros.spin_until(lambda: got, what="the reference")
    np.testing.assert_array_equal(got[0].points[0].effort, expected.tau[7])


def test_an_unreachable_start_stops_the_node_naming_the_range(ros):
    with pytest.raises(NodeStartError, match=r"^rrr_reference: .*\[-24\.295, 114\.295\] deg$"):
        ros.start(RrrReferenceNode, alpha_1a=-0.5, duration=0.01)


def test_a_plan_through_a_singularity_stops_the_node(ros):
    hi = orientation_range(1.5, 1.5)[1]      # vertex 1 with the arm stretched: J is singular on the way
    with pytest.raises(NodeStartError, match=r"^rrr_reference: the planned trajectory is not finite"):
        ros.start(RrrReferenceNode, method="nonredundant", alpha_1a=hi, duration=0.2)
