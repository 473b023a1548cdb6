"""The generic `reference` node (arm_control.reference_node) in this process with rclpy: /clock in, the arm's
reference of the next step out, for flex2 (the default) and for a toy arm, over real DDS messages."""
import pytest

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from arm_common import cdr  # noqa: E402
from arm_common.node_runtime import NodeStartError  # noqa: E402

read = cdr.trajectory_reader()
MS = 1_000_000


def reference_node(context, **params):
    from arm_control.reference_node import ReferenceNode
    return ReferenceNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


def references_after(probe, *clock_ns, count):
    probe.listen(JointTrajectory, "/arm/reference")
    for t_ns in clock_ns:
        probe.publish(Clock, "/clock", cdr.encode_clock(t_ns))
    probe.spin_until(lambda: len(probe.got["/arm/reference"]) >= count, what=f"{count} references")
    return [read(raw) for raw in probe.got["/arm/reference"]]


def test_flex2s_point_reference_by_default_one_step_ahead_of_the_clock(ros_context, probe_for):
    node = reference_node(ros_context, set_point=[0.9, 1.2])
    probe = probe_for(node)
    refs = references_after(probe, 0, count=2)
    assert node.cfg["system"] == "flex2" and [r.stamp_ns for r in refs] == [0, 1 * MS]   # t_0, and t_1 ahead
    for r in refs:   # the set point held: links and motors on it, at rest (flex2's section 3.1 case)
        assert r.joint_names == ("link1", "link2", "motor1", "motor2")
        assert r.positions.tolist() == [0.9, 1.2, 0.9, 1.2] and not r.velocities.any() and not r.accelerations.any()


def test_a_toy_arms_ramp_from_its_own_design(ros_context, probe_for, toy_arm):
    node = reference_node(ros_context, system="toy", Ts=0.01, speed=2.0)
    probe = probe_for(node)
    refs = references_after(probe, 0, 10 * MS, 20 * MS, count=4)
    assert [r.stamp_ns for r in refs] == [0, 10 * MS, 20 * MS, 30 * MS]
    assert [r.positions[0] for r in refs] == pytest.approx([0.0, 0.02, 0.04, 0.06], rel=1e-15, abs=0)
    assert all(r.joint_names == ("q",) and r.velocities.tolist() == [2.0] and r.accelerations.tolist() == [0.0]
               for r in refs)


def test_a_live_change_holds_from_the_first_reference_sent_after_it(ros_context, probe_for, toy_arm):
    node = reference_node(ros_context, system="toy", Ts=0.01, speed=2.0)
    probe = probe_for(node)
    references_after(probe, 0, count=2)
    result = node.set_parameters([Parameter("speed", value=-1.0)])[0]
    assert result.successful and node.cfg["speed"] == 2.0          # pending until the next step
    refs = references_after(probe, 10 * MS, count=3)
    assert refs[2].stamp_ns == 20 * MS and refs[2].positions[0] == pytest.approx(-0.02, rel=1e-15)
    assert refs[2].velocities.tolist() == [-1.0]
    assert node.cfg["speed"] == -1.0


@pytest.mark.parametrize("arm,reason", [("no_such_arm", "unknown system 'no_such_arm'"),
                                        ("flex1", "system 'flex1' has no control design")])
def test_an_arm_without_a_design_stops_the_node_before_it_starts(ros_context, arm, reason):
    with pytest.raises(NodeStartError) as err:
        reference_node(ros_context, system=arm)
    assert str(err.value).startswith(f"reference: parameter 'system' = '{arm}' is invalid: {reason}")
    assert err.value.exit_code == 2
