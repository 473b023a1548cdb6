"""When the recorder may close its bag (arm_recording.end_of_run), without ROS."""
from arm_recording.end_of_run import DRAIN_QUIET_S, EndOfRun

RUN = {"sim", "lqr_pid", "current_driver"}   # the run's nodes (run_info), the recorder apart


def never(*_):
    raise AssertionError("not asked")


def test_the_run_ends_with_the_sims_final_status_once_its_nodes_left_and_the_queue_is_quiet():
    end = EndOfRun(RUN, wait_for_publishers=True, now=0.0)
    assert not end.may_close(10.0, never, never)                   # the run goes on: the graph is not asked
    end.on_status("current_driver", ["exit_code"])                 # not the sim's
    end.on_status("sim", ["steps"])                                # not its final status
    assert not end.run_ended
    end.on_status("sim", ["steps", "exit_code"])
    assert not end.may_close(10.0, lambda: ["recorder", "lqr_pid"], never)     # lqr_pid is still there
    end.last_message = 10.0
    assert not end.may_close(10.0 + 0.9 * DRAIN_QUIET_S, lambda: ["recorder", "other"], never)   # still draining
    assert end.may_close(10.0 + 1.1 * DRAIN_QUIET_S, lambda: ["recorder", "other"], never)
    assert end.exit_code == 0


def test_without_the_node_list_any_publisher_of_a_recorded_topic_holds_it():
    end = EndOfRun(set(), wait_for_publishers=True, now=0.0)
    end.on_status("sim", ["exit_code"])
    assert not end.may_close(5.0, never, lambda: True)
    assert end.may_close(5.0, never, lambda: False)


def test_composed_it_does_not_wait_for_its_neighbours_to_leave():
    end = EndOfRun(RUN, wait_for_publishers=False, now=0.0)
    end.on_status("sim", ["exit_code"])
    assert end.may_close(1.0, never, never)


def test_a_signal_stops_it_after_the_drain_with_exit_130():
    end = EndOfRun(RUN, wait_for_publishers=True, now=0.0)
    end.on_signal(0.0)
    assert end.stop_requested and not end.may_close(0.9 * DRAIN_QUIET_S, never, never)
    assert end.may_close(1.1 * DRAIN_QUIET_S, never, never) and end.exit_code == 130


def test_after_a_signal_the_drain_counts_from_the_signal_not_from_a_message_long_past():
    # A recorder starved of CPU through a run's first steps has written nothing yet: what DDS queued for it
    # must still be taken before the bag closes.
    end = EndOfRun(RUN, wait_for_publishers=True, now=0.0)
    end.on_signal(5.0)
    assert not end.may_close(5.0 + 0.9 * DRAIN_QUIET_S, never, never)
    end.last_message = 5.2                                          # a queued message is taken
    assert not end.may_close(5.0 + 1.1 * DRAIN_QUIET_S, never, never)
    assert end.may_close(5.2 + 1.1 * DRAIN_QUIET_S, never, never)


def test_a_recorder_just_started_has_seen_no_end_no_signal_and_exits_0_if_closed_otherwise():
    end = EndOfRun(RUN, wait_for_publishers=True, now=7.0)
    assert end.run_ended is False and end.stop_requested is False and end.interrupted is False
    assert end.last_message == 7.0 and end.exit_code == 0
    assert end.run_nodes == RUN and end.run_nodes is not RUN     # its own copy


def test_the_drain_is_over_only_after_more_than_drain_quiet_s():
    end = EndOfRun(RUN, wait_for_publishers=True, now=0.0)
    end.on_signal(0.0)
    assert not end.may_close(DRAIN_QUIET_S, never, never)        # exactly DRAIN_QUIET_S: still draining
    assert end.may_close(DRAIN_QUIET_S + 1e-9, never, never)
    assert DRAIN_QUIET_S == 0.3      # the design's drain: 0.3 s without a message (docs/architecture.md)
