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


def test_the_lines_and_codes_the_launcher_reads():
    assert sv.END_OF_RUN == "end of run: exit" and sv.EXIT_NO_ANSWER == 4 and sv.PROGRESS_EVERY_S == 5.0


def test_a_resend_and_the_answer_timeout_need_more_than_their_interval_of_silence():
    s = started(now=0.0)                                      # step 0 at 0.5
    assert s.poll(1.0, lambda: True) is None                  # 0.5 s idle: not yet more than retransmit_s
    assert s.poll(1.0001, lambda: True) == RETRANSMIT
    s.progressed(20.0)
    assert s.poll(30.0, lambda: True) == RETRANSMIT           # 10 s idle: not more than answer_timeout_s
    assert s.poll(30.0001, lambda: True) == NO_ANSWER


def test_the_start_timeout_needs_more_than_its_length_and_the_settle_its_length():
    s = make()
    assert s.poll(60.0, lambda: False) is None and s.poll(60.0001, lambda: False) == NEVER_READY
    s = make(now=1.0)
    assert s.poll(2.0, lambda: True) is None and s.ready_at == 2.0
    assert s.poll(2.4999, lambda: True) is None and s.poll(2.5, lambda: True) == START


def test_a_real_time_run_closes_at_its_closing_time_itself():
    s = started()
    s.free_run(1.0)
    s.close_after(3.0, 0.25)
    assert s.closing_at == 3.25 and s.poll(3.2499, lambda: True) is None and s.poll(3.25, lambda: True) == CLOSE


def test_progress_is_not_due_at_exactly_its_interval_nor_before_the_start_and_the_wall_time_starts_with_step_0():
    s = make(wait_for=())
    assert s.wall_s(100.0) == 0.0
    s.poll(0.0, lambda: True)
    s.poll(0.5, lambda: True)
    assert not s.progress_due(5.0) and s.progress_due(5.0001)
    assert s.wall_s(2.5) == 2.0


def test_nodes_never_announced_are_named_before_endpoints_that_never_matched():
    s = make()
    s.endpoints_waiting = {"sim /joint_states": "0 of 1 readers"}
    assert s.ending(NEVER_READY, 0.0, graph_nodes=["lqr_pid"]) == (
        4, "nodes never ready: lqr_pid, recorder (not in the graph: recorder)")
    s.announced.update({"lqr_pid": Announcement(), "recorder": Announcement()})
    assert s.ending(NEVER_READY, 0.0, graph_nodes=[]) == (
        4, "endpoints never matched: sim /joint_states (0 of 1 readers)")
    assert sv.never_ready(["a"], set(), ["a"]) == (4, "nodes never ready: a (not in the graph: none)")


def test_without_a_progress_setting_a_line_every_5_s():
    from arm_common.parameters import validate
    from arm_sim.parameters import SIM_COMMON_PARAMETERS
    c = validate(SIM_COMMON_PARAMETERS, {})
    del c["progress_every_s"]
    s = Supervisor.from_config(c, now=0.0, command_topic="/arm/motor_current")
    assert s.progress_every_s == 5.0 and s.command_topic == "/arm/motor_current" and s.wait_for == (sv.AUTO,)
    assert (s.start_timeout_s, s.answer_timeout_s) == (60.0, 10.0)


def test_by_default_the_command_is_the_policy_law_and_from_config_reads_the_progress_interval():
    from arm_common import motor_command
    s = Supervisor((), 0.0, 60.0, 0.5, 10.0, now=0.0)
    assert s.command_topic == motor_command.command_topic("policy") and s.progress_every_s == 5.0
    from arm_common.parameters import validate
    from arm_sim.parameters import SIM_COMMON_PARAMETERS
    c = validate(SIM_COMMON_PARAMETERS, {"progress_every_s": 0.5})
    assert Supervisor.from_config(c, now=0.0, command_topic="/x").progress_every_s == 0.5


def test_the_start_timeout_counts_from_the_supervisors_creation():
    s = make(now=1000.0)
    assert s.poll(1059.9, lambda: False) is None and s.poll(1060.01, lambda: False) == NEVER_READY


def test_the_endings_list_every_node_and_endpoint_they_name():
    assert sv.never_ready(["b", "a", "c"], {"c"}, ["x"]) == (4, "nodes never ready: a, b (not in the graph: a, b)")
    assert sv.never_ready(["a"], {"a"}, [], {"sim /clock": "0 of 1 readers", "a /x": "1 of 2 writers"}) == (
        4, "endpoints never matched: sim /clock (0 of 1 readers), a /x (1 of 2 writers)")
    assert sv.no_answer("/arm/motor_current", 0.5, 1.0, ["a", "b", "c"], ["c"])[1] == \
        "no command on /arm/motor_current for t=0.500000 s within 1.0 s (nodes gone: a, b)"
    assert sv.watchdog_ended(["lqr_pid", "feedforward"], 0.0)[1].startswith("lqr_pid, feedforward stopped answering")


def test_a_run_shorter_than_a_second_has_its_rate_too():
    assert sv.run_summary(300, 300_000_000, 0.5, 0)["steps_per_s"] == "600.0"


def test_started_by_hand_step_0_waits_for_a_recorder_and_for_the_announced_nodes_to_close_the_loop():
    s = make(wait_for=(sv.AUTO,))
    sim = ("sim", Announcement({"/joint_states"}, Counter({"/arm/motor_current": 1}), {"/joint_states": 1},
                               {"/arm/motor_current": 1}))
    s.announced["sim"] = sim[1]   # the sim hears its own announcement: it is not one of the nodes it waits for
    assert not s.loop_ready(1, 1, sim)   # nobody else yet
    s.announced["recorder"] = Announcement(set(), Counter({"/joint_states": 1}), {}, {"/joint_states": 1})
    assert not s.loop_ready(1, 1, sim)   # nobody writes the command the sim reads
    assert s.endpoints_waiting == {"sim /arm/motor_current": "no writer announced"}
    s.announced["current_driver"] = Announcement({"/arm/motor_current"}, Counter({"/arm/current/feedback": 1}),
                                                 {"/arm/motor_current": 1}, {"/arm/current/feedback": 0})
    assert not s.loop_ready(1, 1, sim)
    assert s.endpoints_waiting == {"current_driver /arm/current/feedback": "no writer announced"}
    s.announced["lqr_pid"] = Announcement({"/arm/current/feedback"}, Counter(), {"/arm/current/feedback": 1}, {})
    assert not s.loop_ready(1, 1, sim)   # the driver's reader has not matched lqr_pid's writer yet
    assert s.endpoints_waiting == {"current_driver /arm/current/feedback": "0 of 1 writers"}
    s.announced["current_driver"].matched_writers["/arm/current/feedback"] = 1
    assert s.loop_ready(1, 1, sim) and s.awaited == ("recorder", "current_driver", "lqr_pid", "sim")


def test_started_by_hand_without_a_recorder_the_run_ends_naming_it():
    s = make(wait_for=(sv.AUTO,))
    sim = ("sim", Announcement())
    assert not s.loop_ready(1, 1, sim)
    assert s.poll(60.01, lambda: s.loop_ready(1, 1, sim)) == NEVER_READY
    assert s.ending(NEVER_READY, 0.0, ["sim"]) == (sv.EXIT_NO_ANSWER, "nodes never ready: recorder (not in the "
                                                                      "graph: recorder)")


def test_node_names_are_read_without_the_spaces_around_them():
    from arm_common.parameters import validate
    from arm_sim.parameters import SIM_COMMON_PARAMETERS
    c = validate(SIM_COMMON_PARAMETERS, {"wait_for_nodes": " lqr_pid , recorder"})
    assert Supervisor.from_config(c, 0.0, "/arm/motor_current").wait_for == ("lqr_pid", "recorder")
    assert Supervisor.from_config(validate(SIM_COMMON_PARAMETERS, {}), 0.0, "/x").auto
