"""arm_rpp.controller_node: `rpp_controller` built in-process answers a state and a reference of the same stamp
with each joint's current (eq 9's PID here, worked out by hand), publishes its design latched, answers a re-sent
state from the cache (the PID advances once a step), and refuses a controller the plant model cannot run."""
import json

import numpy as np
import pytest

from arm_common.node_runtime import LATCHED_QOS, NodeStartError

rclpy = pytest.importorskip("rclpy")
from builtin_interfaces.msg import Time  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Header, String  # noqa: E402
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint  # noqa: E402

from arm_rpp.controller_node import RppControllerNode  # noqa: E402

JOINTS = ["joint1", "joint2", "joint3"]
TS = 1e-3
TABLE2 = {"joint1": (10.0, 4.0, 0.45), "joint2": (30.0, 6.0, 0.35), "joint3": (20.0, 6.0, 0.90)}


def header(t_ns):
    return Header(stamp=Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000))


def eq9_first_two_samples(error):
    """Eq 9, C = K (1 + 1/(K Ti s) + Td s), as kp = K, ki = 1/Ti, kd = K Td with the derivative filtered by
    Tf = Td/1000 (backward Euler), from rest with e_{-1} = 0 and the error held: u_0 (P and the derivative
    kick) and u_1 (P, one step of integral, the kick decayed by Tf/(Tf + Ts))."""
    u0, u1 = [], []
    for K, Ti, Td in TABLE2.values():
        kp, ki, kd, tf = K, 1.0 / Ti, K * Td, Td / 1000.0
        kick = kd * error / (tf + TS)
        u0.append(kp * error + kick)
        u1.append(kp * error + TS * ki * error + tf / (tf + TS) * kick)
    return np.array(u0), np.array(u1)


def send(states, references, t_ns, position, reference=10.0, names=JOINTS):
    states.publish(JointState(header=header(t_ns), name=names, position=list(position),
                              velocity=[0.0] * len(names), effort=[0.0] * len(names)))
    references.publish(JointTrajectory(header=header(t_ns), joint_names=JOINTS, points=[JointTrajectoryPoint(
        positions=[reference] * 3, velocities=[0.0] * 3, accelerations=[0.0] * 3)]))


def test_the_pids_currents_step_by_step_and_the_cache_of_a_re_sent_state(ros):
    ros.start(RppControllerNode, controller="pid_parallel", model="transfer_function", k_t=[0.5, 2.0, 4.0])
    answers = ros.recorder(JointState, "/arm/current/feedback")
    states, references = ros.publisher(JointState, "/joint_states"), ros.publisher(JointTrajectory, "/arm/reference")
    ros.matched(states, references)
    send(states, references, 0, [0.0] * 3)
    ros.spin_until(lambda: len(answers) == 1, what="the first answer")
    send(states, references, 0, [0.0] * 3)            # re-sent: the cached answer, the PID not advanced
    ros.spin_until(lambda: len(answers) == 2, what="the cached answer")
    send(states, references, 1_000_000, [0.0] * 3)
    ros.spin_until(lambda: len(answers) == 3, what="the second step's answer")
    u0, u1 = eq9_first_two_samples(10.0)
    k_t = np.array([0.5, 2.0, 4.0])
    assert list(answers[0].name) == ["motor1", "motor2", "motor3"]
    np.testing.assert_allclose(answers[0].effort, u0 / k_t, rtol=1e-12)
    assert list(answers[1].effort) == list(answers[0].effort)
    np.testing.assert_allclose(answers[2].effort, u1 / k_t, rtol=1e-12)


def test_the_design_is_published_latched(ros):
    design = ros.recorder(String, "/arm/controller_design", LATCHED_QOS)
    ros.start(RppControllerNode, controller="lqr", model="printed_state_space", Ts=0.002)
    ros.spin_until(lambda: design, what="the design")
    record = json.loads(design[0].data)
    assert (record["controller"], record["model"], record["command"], record["Ts"]) == \
        ("lqr", "printed_state_space", "zoh", 0.002)
    assert record["joints"]["joint3"]["k"] == [-8.6145, -12.4583, -18.4413, -28.5162]   # section 3.2, published


def test_the_lqr_reads_the_printed_models_extra_states_by_name(ros):
    ros.start(RppControllerNode, controller="lqr", model="printed_state_space")
    answers = ros.recorder(JointState, "/arm/current/feedback")
    states, references = ros.publisher(JointState, "/joint_states"), ros.publisher(JointTrajectory, "/arm/reference")
    ros.matched(states, references)
    names = ["joint3_aux", "joint1", "joint2", "joint3", "joint1_aux"]
    states.publish(JointState(header=header(0), name=names, position=[0.5, 0.0, 0.0, 0.0, 0.0],
                              velocity=[0.0] * 5, effort=[0.0] * 5))
    references.publish(JointTrajectory(header=header(0), joint_names=JOINTS, points=[JointTrajectoryPoint(
        positions=[0.0] * 3, velocities=[0.0] * 3, accelerations=[0.0] * 3)]))
    ros.spin_until(lambda: answers, what="the answer")
    # Reference 0 (x_r = 0, u_r = 0): u = −k x, and only joint 3's x3 = 0.5 is non-zero: −(−18.4413) · 0.5.
    np.testing.assert_allclose(answers[0].effort, [0.0, 0.0, 18.4413 * 0.5], rtol=1e-12, atol=1e-15)


def test_a_controller_the_model_cannot_run_stops_the_node_naming_it(ros):
    with pytest.raises(NodeStartError, match=r"^rpp_controller: parameter 'model' = 'transfer_function' is invalid"):
        ros.start(RppControllerNode, controller="lqr", model="transfer_function")
