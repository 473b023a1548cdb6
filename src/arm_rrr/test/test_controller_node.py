"""arm_rrr.controller_node: `rrr_controller` built in-process answers a state and a reference of the same stamp
with the computed-torque currents τ / k_t, whatever the order of the joints, and a re-sent state with the same
answer."""
import numpy as np
import pytest

from arm_rrr.controller_node import split
from arm_rrr.model import RrrParams, coriolis, gravity, mass_matrix

rclpy = pytest.importorskip("rclpy")
from builtin_interfaces.msg import Time  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Header  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402

from arm_rrr.controller_node import RrrControllerNode  # noqa: E402

JOINTS = ["joint1", "joint2", "joint3"]


def header(t_ns):
    return Header(stamp=Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000))


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def computed_torque(q, qd, q_ref, qd_ref, qdd_ref, omega_n, zeta, arm):
    """τ = M(q)(q̈_ref + 2ζω (q̇_ref − q̇) + ω² (q_ref − q)) + c(q, q̇) + g(q), written out."""
    v = qdd_ref + 2 * zeta * omega_n * (qd_ref - qd) + omega_n ** 2 * (q_ref - q)
    return mass_matrix(q, arm) @ v + coriolis(q, qd, arm) + gravity(q, arm)


def test_split_gives_contiguous_positions_and_velocities():
    q, qd = split(np.arange(6.0))
    assert q.tolist() == [0.0, 2.0, 4.0] and qd.tolist() == [1.0, 3.0, 5.0]
    assert q.flags.c_contiguous and qd.flags.c_contiguous


def test_a_state_and_its_reference_get_the_computed_torque_currents(ros):
    ros.start(RrrControllerNode, omega_n=20.0, zeta=0.7, k_t=0.5, masses=[5.0, 2.0, 1.5])
    arm = RrrParams(masses=(5.0, 2.0, 1.5))
    answers = ros.recorder(JointState, "/arm/current/feedback")
    states, references = ros.publisher(JointState, "/joint_states"), ros.publisher(JointTrajectory, "/arm/reference")
    ros.matched(states, references)
    q, qd = np.array([0.6, 1.3, -1.9]), np.array([0.2, -0.1, 0.3])
    q_ref, qd_ref, qdd_ref = q + [0.01, -0.02, 0.005], np.array([0.1, 0.0, -0.2]), np.array([1.0, -2.0, 0.5])
    t = 7_000_000
    # The joints in another order than the controller's: read by name.
    order = [2, 0, 1]
    states.publish(JointState(header=header(t), name=[JOINTS[i] for i in order], position=q[order].tolist(),
                              velocity=qd[order].tolist(), effort=[0.0] * 3))
    references.publish(JointTrajectory(header=header(t), joint_names=JOINTS, points=[JointTrajectoryPoint(
        positions=q_ref.tolist(), velocities=qd_ref.tolist(), accelerations=qdd_ref.tolist())]))
    ros.spin_until(lambda: answers, what="the controller's answer")
    (answer,) = answers
    assert stamp_ns(answer) == t and list(answer.name) == ["motor1", "motor2", "motor3"]
    expected = computed_torque(q, qd, q_ref, qd_ref, qdd_ref, 20.0, 0.7, arm) / 0.5
    np.testing.assert_allclose(answer.effort, expected, rtol=1e-12)
    # The sim re-sends a state it got no answer to: the same answer again, from the cache.
    states.publish(JointState(header=header(t), name=JOINTS, position=(q + 1.0).tolist(), velocity=qd.tolist(),
                              effort=[0.0] * 3))
    ros.spin_until(lambda: len(answers) == 2, what="the cached answer")
    assert list(answers[1].effort) == list(answer.effort)


def test_a_state_alone_is_not_answered(ros):
    ros.start(RrrControllerNode)
    answers = ros.recorder(JointState, "/arm/current/feedback")
    states = ros.publisher(JointState, "/joint_states")
    ros.matched(states)
    states.publish(JointState(header=header(1_000_000), name=JOINTS, position=[0.0] * 3, velocity=[0.0] * 3))
    for _ in range(25):
        ros.executor.spin_once(timeout_sec=0.02)
    assert answers == []
