"""The generic `lqr_pid` node (arm_control.lqr_pid_node) in this process with rclpy: each step's state and
reference, paired by stamp, answered with the feedback of that stamp, over real DDS messages; a toy arm's
currents by hand, flex2's (the default) with its published gain."""
import json

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from arm_common import cdr, messages  # noqa: E402
from arm_common.node_runtime import NodeStartError  # noqa: E402

read = cdr.joint_state_reader()
MS = 1_000_000


def lqr_pid_node(context, **params):
    from arm_control.lqr_pid_node import LqrPidNode
    return LqrPidNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


class Loop:
    """The probe as the sim and the reference: sends a step's state and reference, keeps the answers."""

    def __init__(self, probe, joints=("q",)):
        self.probe, self.joints = probe, joints
        probe.listen(JointState, "/arm/current/feedback")

    def step(self, stamp, x, x_ref, rate=None, answers=None):
        rate = np.zeros(len(x_ref)) if rate is None else rate
        self.probe.publish(JointTrajectory, "/arm/reference", messages.reference_message(stamp, self.joints, x_ref, rate))
        self.probe.publish(JointState, "/joint_states", messages.state_message(stamp, self.joints, np.asarray(x, float)))
        return self.wait(answers)

    def wait(self, answers=None):
        got = self.probe.got["/arm/current/feedback"]
        count = len(got) + 1 if answers is None else answers
        self.probe.spin_until(lambda: len(got) >= count, what="the feedback")
        return read(got[-1])


def test_a_toy_arm_in_zoh_gets_k_times_the_error_at_the_stamp_of_its_step(ros_context, probe_for, toy_arm):
    node = lqr_pid_node(ros_context, system="toy", Ts=0.01, k=2.0, kd=0.5)
    loop = Loop(probe_for(node))
    got = loop.step(30 * MS, x=[0.25, 1.0], x_ref=[1.0, 3.0])
    # 2 (1 − 0.25) + 0.5 (3 − 1) = 2.5
    assert (got.stamp_ns, got.name, got.effort.tolist()) == (30 * MS, ("m",), [2.5])


def test_a_re_sent_state_gets_the_same_answer_and_the_integral_advances_once(ros_context, probe_for, toy_arm):
    node = lqr_pid_node(ros_context, system="toy", Ts=0.01, k=0.0, kd=0.0, ki=10.0)
    probe = probe_for(node)
    loop = Loop(probe)
    first = loop.step(0, x=[0.0, 0.0], x_ref=[1.0, 0.0])
    assert first.effort.tolist() == [0.0]                                   # the integral is still empty
    probe.publish(JointState, "/joint_states", messages.state_message(0, ("q",), np.zeros(2)))   # the sim re-sent it
    again = loop.wait()
    assert again.stamp_ns == 0 and again.effort.tolist() == [0.0]
    second = loop.step(10 * MS, x=[0.0, 0.0], x_ref=[1.0, 0.0])
    assert second.effort[0] == pytest.approx(10.0 * 1.0 * 0.01, rel=1e-15)  # z = e·Ts once, not twice


def test_in_policy_the_answer_is_the_law_for_the_drive(ros_context, probe_for, toy_arm):
    node = lqr_pid_node(ros_context, system="toy", Ts=0.01, command="policy", k=2.0, kd=0.5)
    loop = Loop(probe_for(node))
    got = loop.step(10 * MS, x=[0.25, 1.0], x_ref=[1.0, 3.0], rate=[3.0, -4.0])
    law = messages.law_from_message(got, ("q",), ("m",))
    assert got.stamp_ns == 10 * MS and law.gain.tolist() == [[2.0, 0.5]] and law.current.tolist() == [0.0]
    assert law.reference.tolist() == [1.0, 3.0] and law.reference_rate.tolist() == [3.0, -4.0]


def test_the_design_is_published_latched_for_the_recording(ros_context, probe_for, toy_arm):
    node = lqr_pid_node(ros_context, system="toy", k=1.5, kd=0.25)
    probe = probe_for(node)
    probe.listen(String, "/arm/controller_design")     # joins after the publish: latched, it still gets it
    probe.spin_until(lambda: probe.got["/arm/controller_design"], what="the design")
    from rclpy.serialization import deserialize_message
    assert json.loads(deserialize_message(probe.got["/arm/controller_design"][0], String).data) == \
        {"K": [[1.5, 0.25]], "ki": 0.0}


def test_a_live_gain_holds_from_the_next_step_and_the_design_follows(ros_context, probe_for, toy_arm):
    node = lqr_pid_node(ros_context, system="toy", Ts=0.01, k=2.0, kd=0.0, ki=1.0)
    probe = probe_for(node)
    loop = Loop(probe)
    loop.step(0, x=[0.0, 0.0], x_ref=[1.0, 0.0])
    assert node.set_parameters([Parameter("k", value=3.0)])[0].successful
    got = loop.step(10 * MS, x=[0.0, 0.0], x_ref=[1.0, 0.0])
    assert got.effort[0] == pytest.approx(3.0 + 1.0 * 0.01, rel=1e-15)      # the new K, the integral kept
    assert node.law.K.tolist() == [[3.0, 0.0]]
    probe.listen(String, "/arm/controller_design")
    probe.spin_until(lambda: len(probe.got["/arm/controller_design"]) >= 2, what="both designs")


def test_a_live_change_the_design_cannot_run_is_refused_with_its_reason(ros_context, toy_arm):
    node = lqr_pid_node(ros_context, system="toy")
    refused = node.set_parameters([Parameter("k", value=-1.0)])[0]
    assert not refused.successful
    assert refused.reason == "lqr_pid: these weights give no gain: k = -1.0 destabilises the toy arm"
    fixed = node.set_parameters([Parameter("kd", value=1.0)])[0]
    assert not fixed.successful and fixed.reason == "lqr_pid: kd is fixed once the run starts"
    assert node.pending_parameters == {}
    node.destroy_node()


def test_flex2_by_default_with_the_published_gain(ros_context, probe_for):
    from arm_flex2.gains import PUBLISHED_K
    node = lqr_pid_node(ros_context, command="zoh")
    joints = ("link1", "link2", "motor1", "motor2")
    loop = Loop(probe_for(node), joints)
    x = np.array([0.1, 0.0, 0.2, 0.0, 0.1, 0.0, 0.2, 0.0])
    x_ref = np.array([0.9, 0.0, 1.2, 0.0, 0.9, 0.0, 1.2, 0.0])
    got = loop.step(5 * MS, x, x_ref)
    assert node.cfg["system"] == "flex2" and got.name == ("motor1", "motor2")
    assert np.allclose(got.effort, PUBLISHED_K @ (x_ref - x), rtol=1e-12, atol=0)


@pytest.mark.parametrize("params,error", [
    ({"system": "no_such_arm"}, "lqr_pid: parameter 'system' = 'no_such_arm' is invalid: unknown system"),
    ({"system": "flex1"}, "lqr_pid: parameter 'system' = 'flex1' is invalid: system 'flex1' has no control design"),
    ({"system": "toy", "k": -2.0}, "lqr_pid: k = -2.0 destabilises the toy arm"),
])
def test_an_arm_or_gains_that_cannot_run_stop_the_node_before_it_starts(ros_context, toy_arm, params, error):
    with pytest.raises(NodeStartError) as err:
        lqr_pid_node(ros_context, **params)
    assert str(err.value).startswith(error) and err.value.exit_code == 2
