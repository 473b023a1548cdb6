"""`flex1_controller` (arm_flex1.controller_node) as rclpy runs it: the node built in this process, in a ROS
domain of its own, answers real /joint_states messages on /arm/current/feedback and publishes its design; the
executable refuses weights without a stabilising LQR."""
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from arm_common.errors import EXIT_BAD_INPUT  # noqa: E402
from arm_common.node_runtime import LATCHED_QOS, RUN_QOS, NodeStartError  # noqa: E402
from arm_flex1.controller_node import Flex1ControllerNode, main  # noqa: E402

SETPOINT = 0.7


@pytest.fixture
def domain():
    from arm_bringup.launcher import DomainLease
    lease = DomainLease()
    yield lease.domain
    lease.release()


@pytest.fixture
def context(domain):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    yield context
    rclpy.shutdown(context=context)


class Peer:
    """The sim's side of the controller: publishes states, keeps the answers and the design."""

    def __init__(self, context):
        from rclpy.executors import SingleThreadedExecutor
        self.node = rclpy.create_node("flex1_controller_test_peer", context=context)
        self.states = self.node.create_publisher(JointState, "/joint_states", RUN_QOS)
        self.answers, self.designs = [], []
        self.node.create_subscription(JointState, "/arm/current/feedback", self.answers.append, RUN_QOS)
        self.node.create_subscription(String, "/arm/controller_design", self.designs.append, LATCHED_QOS)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def spin_until(self, done, timeout_s=20.0):
        end = time.monotonic() + timeout_s
        while not done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
        assert done(), "no answer in time"

    def send(self, t_ns, link, motor):
        msg = JointState(name=["link", "motor"], position=list(link[:1]) + list(motor[:1]),
                         velocity=[link[1], motor[1]], effort=[0.0, 0.0])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        self.states.publish(msg)


def test_the_node_answers_each_state_with_the_lqr_current_of_its_stamp(context):
    controller = Flex1ControllerNode(context=context, parameter_overrides=[Parameter("setpoint", value=SETPOINT)])
    peer = Peer(context)
    peer.executor.add_node(controller)
    try:
        peer.spin_until(lambda: peer.designs and peer.states.get_subscription_count() > 0)
        design = json.loads(peer.designs[-1].data)
        assert design["controller"] == "lqr_gravity_ff" and design["setpoint"] == SETPOINT
        assert design["Q"] == [100.0, 1.0, 1.0, 0.01] and design["R"] == 1.0
        K, x_star, i_star = np.array(design["K"]), np.array(design["x_star"]), design["i_star"]
        # The link holds its set point against gravity: i* = M g L sin q1* / k_t with the default arm.
        assert i_star == pytest.approx(1.0 * 9.81 * 0.3 * np.sin(SETPOINT) / 2.6, rel=1e-12)
        peer.send(2_000_000, (0.5, 0.1), (0.6, -0.2))
        peer.spin_until(lambda: len(peer.answers) == 1)
        answer = peer.answers[0]
        x = np.array([0.5, 0.1, 0.6, -0.2])
        assert list(answer.name) == ["motor"]
        assert (answer.header.stamp.sec, answer.header.stamp.nanosec) == (0, 2_000_000)
        assert answer.effort[0] == pytest.approx(i_star - K @ (x - x_star), rel=1e-12)
        # The sim re-sends a state it got no answer to: the node sends its answer of that stamp again.
        peer.send(2_000_000, (9.0, 9.0), (9.0, 9.0))
        peer.spin_until(lambda: len(peer.answers) == 2)
        assert peer.answers[1].effort[0] == answer.effort[0]
        peer.send(3_000_000, tuple(x_star[:2]), tuple(x_star[2:]))
        peer.spin_until(lambda: len(peer.answers) == 3)
        assert peer.answers[2].effort[0] == pytest.approx(i_star, rel=1e-12)   # on the set point: i* alone
    finally:
        peer.executor.shutdown()
        controller.destroy_node()
        peer.node.destroy_node()


def test_weights_without_a_stabilising_lqr_stop_the_node_naming_them(context):
    with pytest.raises(NodeStartError, match=r"^flex1_controller: parameters 'Q' = \[0\.0, 0\.0, 0\.0, 0\.0\], "
                                             r"'R' = 1\.0: no stabilising LQR"):
        Flex1ControllerNode(context=context, parameter_overrides=[Parameter("Q", value=[0.0] * 4),
                                                                 Parameter("b", value=0.0)])


def test_the_executable_exits_on_bad_weights_with_the_bad_input_code(domain):
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "PYTHONPATH": os.pathsep.join(sys.path)}
    run = subprocess.run([sys.executable, "-c", "from arm_flex1.controller_node import main; main()",
                          "--ros-args", "-p", "Q:=[0.0, 0.0, 0.0, 0.0]", "-p", "b:=0.0"],
                         env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == EXIT_BAD_INPUT
    assert "error: flex1_controller: parameters 'Q' = [0.0, 0.0, 0.0, 0.0]" in run.stderr
    assert main.node_factory is Flex1ControllerNode
