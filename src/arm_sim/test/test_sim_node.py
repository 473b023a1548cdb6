"""The `sim` node (arm_sim.sim_node) in this process with rclpy: a probe answers each /joint_states with the motor
current of its stamp, as the controller and the driver would, over real DDS messages. flex1's plant (zoh, four
states) keeps the runs short. The lockstep run must equal the twin of the same loop bit for bit."""
import json
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from arm_common import cdr, messages  # noqa: E402
from arm_common.motor_law import MotorLaw  # noqa: E402
from arm_common.node_runtime import NodeStartError  # noqa: E402
from arm_sim.divergence import DivergenceCheck  # noqa: E402
from arm_sim.realtime_timing import LOOP_TIMING_NAMES  # noqa: E402
from arm_sim.twin import run_lockstep  # noqa: E402

STORE = get_typestore(Stores.ROS2_JAZZY)
read_state = cdr.joint_state_reader()
TS = 0.01


def sim_node(context, **params):
    from arm_sim.sim_node import SimNode
    values = {"system": "flex1", "command": "zoh", "Ts": TS, "duration": 0.05, "display_hz": 0.0, "wait_for_nodes": "",
              **params}
    return SimNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])


def current_for(state: cdr.JointStateData) -> float:
    """The probe's controller: a state feedback, so that a wrong state gives a wrong current."""
    return 2.0 - 0.5 * state.position[0] - 0.1 * state.velocity[1]


def answering(probe, current=current_for, names=("motor",), stamp_shift=0):
    """The probe answers every /joint_states with the current of its stamp (once per stamp)."""
    answered = set()

    def answer(raw):
        state = read_state(raw)
        if state.stamp_ns in answered:
            return
        answered.add(state.stamp_ns)
        probe.publisher(JointState, "/arm/motor_current").publish(
            messages.joint_state(state.stamp_ns + stamp_shift, names, effort=[current(state)] + [0.0] * (len(names) - 1)))
    probe.listen(JointState, "/joint_states", callback=answer)
    probe.publisher(JointState, "/arm/motor_current")


def final_status(probe):
    (raw,) = probe.got["/diagnostics"]
    (status,) = STORE.deserialize_cdr(raw, "diagnostic_msgs/msg/DiagnosticArray").status
    return status.level, status.message, {kv.key: kv.value for kv in status.values}


def first_copies(raws):
    states = {}
    for raw in raws:
        s = read_state(raw)
        states.setdefault(s.stamp_ns, s)
    return [states[k] for k in sorted(states)]


def run(probe, node, timeout=30.0):
    """Spin until the run ended and its final status arrived, then a moment more for the last messages."""
    probe.listen(DiagnosticArray, "/diagnostics")
    probe.spin_until(lambda: node.done and probe.got["/diagnostics"], timeout=timeout, what="end of the run")
    probe.spin_for(0.1)


def test_a_lockstep_run_equals_its_twin_bit_for_bit_and_ends_with_exit_0(ros_context, probe_for, capsys):
    node = sim_node(ros_context)
    probe = probe_for(node)
    probe.listen(Clock, "/clock")
    answering(probe)
    run(probe, node)
    from arm_flex1.plant import plant_from_config
    twin = run_lockstep(plant_from_config(node.cfg), lambda m: MotorLaw(current=np.array([
        2.0 - 0.5 * m.position[0] - 0.1 * m.velocity[1]])), TS, 0.05, DivergenceCheck(node.cfg["divergence_limit"]))
    states = first_copies(probe.got["/joint_states"])
    assert [s.stamp_ns for s in states] == [k * 10_000_000 for k in range(6)]
    assert np.array_equal([s.position for s in states], twin.x[:, 0::2])
    assert np.array_equal([s.velocity for s in states], twin.x[:, 1::2])
    assert states[0].name == ("link", "motor")
    # The effort of a state is measured with the current applied over the step that ended at it.
    assert np.array_equal(states[3].effort, [100.0 * (twin.x[3, 2] - twin.x[3, 0]), 2.6 * twin.current[2, 0]])
    assert sorted({cdr.stamp_of(c) for c in probe.got["/clock"]}) == [s.stamp_ns for s in states]
    assert node.exit_code == 0 and node.exit_code_when_stopped() == 0
    level, message, values = final_status(probe)
    assert (level, message) == (0, "run complete")
    assert values["steps"] == "5" and values["final_stamp_ns"] == "50000000" and values["exit_code"] == "0"
    assert values["stale"] == "0"
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "progress 0/5" and out[-1] == "end of run: exit 0"


def test_a_command_for_another_step_is_stale_and_a_silent_step_is_resent(ros_context, probe_for):
    node = sim_node(ros_context, duration=0.02, retransmit_s=0.05)
    probe = probe_for(node)
    answered = []

    def answer_late(raw):
        state = read_state(raw)
        answered.append(state.stamp_ns)
        wrong = state.stamp_ns + 10_000_000 if answered.count(state.stamp_ns) == 1 else state.stamp_ns
        probe.publisher(JointState, "/arm/motor_current").publish(
            messages.joint_state(wrong, ("motor",), effort=[1.0]))
    probe.listen(JointState, "/joint_states", callback=answer_late)
    run(probe, node)
    _, message, values = final_status(probe)
    assert message == "run complete" and node.exit_code == 0
    # each step's first answer named the next step (stale); the re-sent state got the right one
    assert int(values["stale"]) == 2 and int(values["retransmits"]) >= 2
    assert answered.count(0) >= 2 and answered.count(10_000_000) >= 2


def test_no_command_within_the_answer_timeout_ends_the_run_with_exit_4(ros_context, probe_for):
    node = sim_node(ros_context, retransmit_s=0.02, answer_timeout_s=0.15)
    probe = probe_for(node)
    probe.listen(JointState, "/joint_states")
    run(probe, node)
    level, message, values = final_status(probe)
    assert node.exit_code == 4 and level == 2 and values["exit_code"] == "4" and values["steps"] == "0"
    assert message == "no command on /arm/motor_current for t=0.000000 s within 0.15 s (every node is still in the graph)"
    assert int(values["retransmits"]) >= 3
    assert len(probe.got["/joint_states"]) == 1 + int(values["retransmits"])   # step 0 and each re-send


def test_nodes_that_never_announce_end_the_run_after_the_start_timeout(ros_context, probe_for):
    node = sim_node(ros_context, wait_for_nodes="lqr_pid,recorder", start_timeout_s=0.1)
    probe = probe_for(node)
    run(probe, node)
    _, message, _ = final_status(probe)
    assert node.exit_code == 4 and message == "nodes never ready: lqr_pid, recorder (not in the graph: lqr_pid, recorder)"
    assert probe.got["/joint_states"] == []


def test_a_diverged_state_ends_the_run_with_exit_3(ros_context, probe_for):
    node = sim_node(ros_context, divergence_limit=1.0)
    probe = probe_for(node)
    answering(probe, current=lambda state: 1e3)
    run(probe, node)
    _, message, values = final_status(probe)
    assert node.exit_code == 3 and message.startswith("diverged at t=0.0") and int(values["steps"]) < 5


def test_a_command_flagged_by_the_drivers_watchdog_ends_the_run_naming_the_silent_node(ros_context, probe_for):
    node = sim_node(ros_context)
    probe = probe_for(node)
    answering(probe, names=("motor", "watchdog/lqr_pid"))
    run(probe, node)
    _, message, values = final_status(probe)
    assert node.exit_code == 4 and values["steps"] == "1"
    assert message == ("lqr_pid stopped answering: the driver's watchdog sent the safe command for t=0.000000 s; "
                       "run ended")


def test_a_malformed_or_non_finite_command_is_never_applied(ros_context, probe_for):
    node = sim_node(ros_context, duration=0.01, retransmit_s=0.05)
    probe = probe_for(node)
    sent = []

    def answer(raw):
        stamp = read_state(raw).stamp_ns
        sent.append(stamp)
        bad = [messages.joint_state(stamp, ("other",), effort=[1.0]),
               messages.joint_state(stamp, ("motor",), effort=[float("nan")])]
        pub = probe.publisher(JointState, "/arm/motor_current")
        pub.publish(bad[len(sent) - 1] if len(sent) <= 2 else messages.joint_state(stamp, ("motor",), effort=[0.5]))
    probe.listen(JointState, "/joint_states", callback=answer)
    run(probe, node)
    _, _, values = final_status(probe)
    assert node.exit_code == 0 and values["steps"] == "1"
    assert values["stale"] == "1" and values["rejected_non_finite"] == "1"


@pytest.mark.parametrize("thread", [True, False])
def test_a_realtime_run_ticks_every_step_publishes_its_timing_and_closes_with_exit_0(ros_context, probe_for, thread):
    node = sim_node(ros_context, clock="realtime", realtime_thread=thread, duration=0.1, realtime_gc="normal")
    probe = probe_for(node)
    probe.listen(JointState, "/arm/loop_timing")
    answering(probe)
    run(probe, node)
    level, message, values = final_status(probe)
    assert (level, message, node.exit_code) == (0, "run complete (realtime)", 0)
    assert values["steps"] == "10" and values["exit_code"] == "0"
    assert sum(int(values[f"rt_{c}"]) for c in ("on_time", "late", "too_late")) + int(values["rt_lost"]) == 10
    timing = [read_state(raw) for raw in probe.got["/arm/loop_timing"]]
    assert [t.stamp_ns for t in timing] == [k * 10_000_000 for k in range(10)]
    assert all(t.name == LOOP_TIMING_NAMES and len(t.effort) == 4 for t in timing)
    stamps = sorted({read_state(raw).stamp_ns for raw in probe.got["/joint_states"]})
    assert stamps == [k * 10_000_000 for k in range(11)]


def test_a_realtime_run_whose_commands_stop_holds_the_last_law_and_still_completes(ros_context, probe_for):
    node = sim_node(ros_context, clock="realtime", duration=0.05, realtime_gc="disabled")
    probe = probe_for(node)
    answering(probe, current=lambda state: 0.5 if state.stamp_ns == 0 else float("nan"))
    run(probe, node)
    import gc
    assert gc.isenabled()                     # `disabled` holds the collector only until the run's end
    _, message, values = final_status(probe)
    assert node.exit_code == 0 and int(values["rt_held"]) >= 4 and values["rejected_non_finite"] == "4"


def test_a_stopped_run_that_had_not_ended_exits_130(ros_context):
    node = sim_node(ros_context)
    assert not node.done and node.exit_code_when_stopped() == 130
    node.destroy_node()


@pytest.mark.parametrize("params,error", [
    ({"system": "no_such_arm"}, "sim: parameter 'system' = 'no_such_arm' is invalid"),
    ({"command": "policy"}, "sim: parameter 'command' = 'policy' is invalid for system 'flex1': allowed 'zoh'"),
    ({"run_settings": "[1, 2]"}, "sim: parameter 'run_settings' = '[1, 2]' is invalid: allowed a JSON object"),
    ({"run_settings": "{not json"}, "sim: parameter 'run_settings' = '{not json' is invalid: allowed a JSON object"),
    ({"Ts": -1.0}, "sim: parameter 'Ts' = -1.0 is invalid"),
])
def test_a_bad_parameter_stops_the_node_before_it_starts(ros_context, params, error):
    with pytest.raises(NodeStartError) as err:
        sim_node(ros_context, **params)
    assert str(err.value).startswith(error) and err.value.exit_code == 2


def test_the_run_settings_json_object_is_accepted(ros_context):
    node = sim_node(ros_context, run_settings=json.dumps({"Ts": 0.01}), scenario="flex1-step")
    assert node.cfg["scenario"] == "flex1-step"
    node.destroy_node()


def test_the_3d_view_shows_every_display_every_step(ros_context, probe_for):
    from visualization_msgs.msg import MarkerArray
    node = sim_node(ros_context, display_hz=50.0)          # a frame every 2 steps of 10 ms
    probe = probe_for(node)
    probe.listen(MarkerArray, "/arm/markers")
    probe.listen(JointState, "/arm/applied_current")
    answering(probe)
    run(probe, node)
    shown = [read_state(raw).stamp_ns for raw in probe.got["/arm/applied_current"]]
    assert shown == [0, 20_000_000, 40_000_000] and len(probe.got["/arm/markers"]) == 3


def test_a_run_a_stop_signal_cuts_short_says_so_with_its_steps_and_wall_time(ros_context, probe_for, capsys):
    created = time.monotonic()
    node = sim_node(ros_context, duration=10.0)
    probe = probe_for(node)
    answering(probe, names=("motor",))
    probe.listen(DiagnosticArray, "/diagnostics")
    probe.spin_until(lambda: node.loop.k >= 3, what="three steps")
    node.close(ack_timeout_s=0.5)   # what run_node does once a signal ended the spin
    probe.spin_until(lambda: probe.got["/diagnostics"], what="the final status")
    level, message, values = final_status(probe)
    steps = int(values["steps"])
    assert level == 2 and values["exit_code"] == "130" and node.exit_code_when_stopped() == 130
    assert message == f"interrupted at t={steps * TS:.6f} s by a stop signal" and steps >= 3
    wall = float(values["wall_s"])
    assert 0.0005 < wall < time.monotonic() - created
    # steps/s of the unrounded wall time: within what rounding wall_s to 1 ms leaves
    assert steps / (wall + 0.0005) - 0.05 <= float(values["steps_per_s"]) <= steps / (wall - 0.0005) + 0.05
    assert "end of run" not in capsys.readouterr().out   # it did not end by itself
