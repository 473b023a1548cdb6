"""The simulator's start handshake, retransmission back-off and timeouts (arm_sim.supervisor), without ROS."""
from collections import Counter

from arm_common.readiness import Announcement
from arm_sim import supervisor as sv
from arm_sim.supervisor import CLOSE, NEVER_READY, NO_ANSWER, RETRANSMIT, START, Supervisor


SIM = ("sim", Announcement())   # the sim's own announcement, holding nobody to matches


def make(wait_for=("lqr_pid", "recorder"), now=0.0):
    return Supervisor(wait_for, settle_s=0.5, start_timeout_s=60.0, retransmit_s=0.5, answer_timeout_s=10.0,
                      now=now, command_topic="/arm/motor_current")


def started(now=0.0):
    s = make(wait_for=(), now=now)
    assert s.poll(now, lambda: True) is None          # ready at once, then the settle
    assert s.poll(now + 0.5, lambda: True) == START
    return s


def test_the_loop_is_ready_once_every_node_announced_and_both_endpoints_matched():
    s = make()
    s.announced["lqr_pid"] = Announcement()
    assert not s.loop_ready(command_publishers=1, state_subscribers=1, own=SIM)     # the recorder has not announced
    s.announced["recorder"] = Announcement()
    assert not s.loop_ready(command_publishers=0, state_subscribers=1, own=SIM)
    assert not s.loop_ready(command_publishers=1, state_subscribers=0, own=SIM)
    assert s.loop_ready(command_publishers=1, state_subscribers=1, own=SIM)
    assert make(wait_for=()).loop_ready(0, 0, SIM)                               # nothing to wait for


def test_the_loop_waits_for_every_writer_to_match_its_declared_readers_and_says_which_never_did():
    s = make()
    s.announced["lqr_pid"] = Announcement({"/arm/current/feedback"}, Counter({"/joint_states": 1}),
                                          {"/arm/current/feedback": 1}, {"/joint_states": 1})
    s.announced["recorder"] = Announcement(set(), Counter({"/joint_states": 1, "/arm/current/feedback": 1}), {},
                                           {"/joint_states": 1, "/arm/current/feedback": 1})
    sim = Announcement({"/joint_states"}, Counter({"/arm/current/feedback": 1}), {"/joint_states": 2},
                       {"/arm/current/feedback": 1})
    # lqr_pid's writer has matched the sim's reader but not yet the recorder's.
    assert not s.loop_ready(1, 1, ("sim", sim))
    assert s.poll(60.01, lambda: s.loop_ready(1, 1, ("sim", sim))) == NEVER_READY
    code, message = s.ending(NEVER_READY, 0.0, graph_nodes=["sim", "lqr_pid", "recorder"])
    assert code == sv.EXIT_NO_ANSWER
    assert message == "endpoints never matched: lqr_pid /arm/current/feedback (1 of 2 readers)"
    s.announced["lqr_pid"].matched["/arm/current/feedback"] = 2    # its next announcement
    assert s.loop_ready(1, 1, ("sim", sim))


def test_step_0_goes_a_settle_after_the_loop_was_first_ready_and_readiness_is_asked_only_until_then():
    s = make()
    asked = []

    def ready():
        asked.append(True)
        return len(asked) >= 2
    assert s.poll(1.0, ready) is None
    assert s.poll(2.0, ready) is None and s.ready_at == 2.0
    assert s.poll(2.4, ready) is None and len(asked) == 2                     # settling: not asked again
    assert s.poll(2.5, ready) == START and s.started and s.started_at == 2.5
    assert s.poll(2.6, ready) is None and len(asked) == 2


def test_a_loop_never_ready_ends_the_run_after_the_start_timeout_and_names_who_is_missing():
    s = make()
    s.announced["lqr_pid"] = Announcement()
    assert s.poll(60.0, lambda: False) is None
    assert s.poll(60.01, lambda: False) == NEVER_READY
    code, message = s.ending(NEVER_READY, 0.0, graph_nodes=["sim", "lqr_pid"])
    assert code == sv.EXIT_NO_ANSWER
    assert message == "nodes never ready: recorder (not in the graph: recorder)"


def test_once_ready_the_start_timeout_no_longer_applies():
    s = make()
    assert s.poll(59.9, lambda: True) is None
    assert s.poll(70.0, lambda: False) == START


def test_a_silent_step_is_resent_with_a_growing_interval_and_progress_restarts_the_back_off():
    s = started()
    resent = [t for t in (0.9, 1.01, 1.4, 1.51, 1.9, 2.01, 2.02) if s.poll(t, lambda: True) == RETRANSMIT]
    # 0.5 s idle, then 1.0 s, then 1.5 s after the last progress (at 0.5).
    assert resent == [1.01, 1.51, 2.01]
    s.progressed(3.0)
    assert s.poll(3.4, lambda: True) is None and s.poll(3.51, lambda: True) == RETRANSMIT


def test_no_answer_within_the_timeout_ends_the_run_naming_the_nodes_gone():
    s = make()
    s.poll(0.0, lambda: True)
    s.poll(0.5, lambda: True)
    assert s.poll(10.51, lambda: True) == NO_ANSWER
    assert s.ending(NO_ANSWER, 0.0042, graph_nodes=["sim", "recorder"]) == (
        sv.EXIT_NO_ANSWER, "no command on /arm/motor_current for t=0.004200 s within 10.0 s (nodes gone: lqr_pid)")
    assert s.ending(NO_ANSWER, 0.0, graph_nodes=["lqr_pid", "recorder"])[1].endswith(
        "(every node is still in the graph)")


def test_a_free_running_clock_neither_resends_nor_times_out_and_closes_when_told():
    s = started()
    s.free_run(0.75)
    assert s.started_at == 0.75 and s.wall_s(1.75) == 1.0
    assert s.poll(100.0, lambda: True) is None                # no retransmission, no answer timeout
    s.close_after(100.0, 0.05)
    assert s.poll(100.04, lambda: True) is None and s.poll(100.06, lambda: True) == CLOSE
    assert s.ending(CLOSE, 0.0, []) == (0, "run complete (realtime)")


def test_progress_is_due_every_progress_every_s_once_started():
    s = make(wait_for=())
    s.progress_every_s = 0.5                                  # what `arm run` asks, for its bar
    assert not s.progress_due(5.0)                            # not started
    s.poll(5.0, lambda: True)
    s.poll(5.5, lambda: True)
    assert s.progress_due(5.6) and not s.progress_due(6.0) and s.progress_due(6.11)


def test_progress_is_a_line_every_few_seconds_by_default():
    """Under `ros2 launch` or `ros2 run` nobody asks for more: 184 lines a run was noise."""
    s = make(wait_for=())
    s.poll(0.0, lambda: True)
    s.poll(0.5, lambda: True)                                 # step 0, after the settle
    assert s.progress_due(5.1) and not s.progress_due(9.9) and s.progress_due(10.2)


def test_the_endings_say_who_and_when():
    assert sv.watchdog_ended(["lqr_pid"], 0.0205) == (
        sv.EXIT_NO_ANSWER, "lqr_pid stopped answering: the driver's watchdog sent the safe command for "
                           "t=0.020500 s; run ended")
    summary = sv.run_summary(steps=300, final_stamp_ns=300_000_000, wall_s=2.0, code=0)
    assert summary == {"steps": 300, "final_stamp_ns": 300_000_000, "wall_s": "2.000", "steps_per_s": "150.0",
                       "exit_code": 0}
    assert sv.run_summary(0, 0, 0.0, 4)["steps_per_s"] == "0"


def test_from_config_reads_the_sim_parameters():
    from arm_common.parameters import validate
    from arm_sim.parameters import SIM_COMMON_PARAMETERS
    c = validate(SIM_COMMON_PARAMETERS, {"wait_for_nodes": "a,,b", "retransmit_s": 0.25})
    s = Supervisor.from_config(c, now=1.0, command_topic="/arm/motor_command")
    assert s.wait_for == ("a", "b") and s.retransmit_s == 0.25 and s.settle_s == 0.0
