"""The start-up readiness rules (arm_common.readiness), without ROS: the recorder's readers, every writer."""
from collections import Counter

from arm_common.readiness import (MATCHED_KEY, MATCHED_WRITERS_KEY, PUBLISHES_KEY, READY_TOPIC, SUBSCRIBES_KEY, Announcement,
                                  expected_writers, matched_value, parse_announcement, parse_publishes,
                                  open_inputs, publishes_value, subscribes_value, unmatched, unmatched_endpoints)

NODES = ["sim", "lqr_pid", "current_driver"]
ANNOUNCED = {"sim": Announcement({"/clock", "/joint_states", "/diagnostics"}),
             "lqr_pid": Announcement({"/arm/current/feedback"}),
             "current_driver": Announcement({"/arm/motor_current", "/diagnostics"})}


def test_the_announcement_lists_the_nodes_own_topics_and_reads_back():
    value = publishes_value(["/rosout", "/joint_states", "/parameter_events", READY_TOPIC, "/clock", "/clock"])
    assert value == "/clock,/joint_states"
    assert parse_publishes(value) == {"/clock", "/joint_states"} and parse_publishes("") == set()
    values = {PUBLISHES_KEY: value, SUBSCRIBES_KEY: subscribes_value(["/arm/reference", "/rosout", "/arm/reference"]),
              MATCHED_KEY: matched_value({"/clock": 2, "/joint_states": 0, READY_TOPIC: 4}),
              MATCHED_WRITERS_KEY: matched_value({"/arm/reference": 1})}
    ann = parse_announcement(values)
    assert ann.publishes == {"/clock", "/joint_states"}
    assert ann.subscribes == Counter({"/arm/reference": 2})       # a topic read twice counts twice
    assert ann.matched == {"/clock": 2, "/joint_states": 0} and ann.matched_writers == {"/arm/reference": 1}
    # A node that reports no matches (not built on our node runtime) is not held to them.
    assert parse_announcement({PUBLISHES_KEY: value}).matched is None


def test_expected_writers_count_every_declaring_node():
    assert expected_writers(ANNOUNCED, NODES)["/diagnostics"] == 2
    assert expected_writers(ANNOUNCED, ["sim"])["/arm/current/feedback"] == 0


def test_ready_only_when_every_node_announced_and_every_declared_writer_matched():
    matched = {"/clock": 1, "/joint_states": 1, "/diagnostics": 2, "/arm/current/feedback": 1,
               "/arm/motor_current": 1, "/arm/reference": 0}
    assert unmatched(ANNOUNCED, NODES, matched) == {}
    # A writer the recorder's reader has not matched yet (the late join that loses samples).
    assert unmatched(ANNOUNCED, NODES, {**matched, "/diagnostics": 1}) == {"/diagnostics": (1, 2)}
    # A node not announced yet: its writers are unknown, so it is waited for by name.
    partial = {n: t for n, t in ANNOUNCED.items() if n != "lqr_pid"}
    assert unmatched(partial, NODES, matched) == {"lqr_pid": "not announced"}
    # A foreign extra writer (another participant) does not hold the recorder back.
    assert unmatched(ANNOUNCED, NODES, {**matched, "/clock": 3}) == {}


def loop(sim_readers, lqr_readers, recorder_writers=None):
    """sim -> lqr_pid -> sim, with the recorder reading both; each writer's matched readers as given."""
    return {"sim": Announcement({"/joint_states"}, Counter({"/arm/current/feedback": 1}), sim_readers,
                                {"/arm/current/feedback": 1}),
            "lqr_pid": Announcement({"/arm/current/feedback"}, Counter({"/joint_states": 1}), lqr_readers,
                                    {"/joint_states": 1}),
            "recorder": Announcement(set(), Counter(["/joint_states", "/arm/current/feedback"]), {},
                                     recorder_writers or {"/joint_states": 1, "/arm/current/feedback": 1})}


def test_step_0_waits_until_every_writer_and_reader_has_matched_what_the_nodes_declare():
    nodes = ["sim", "lqr_pid", "recorder"]
    assert unmatched_endpoints(loop({"/joint_states": 2}, {"/arm/current/feedback": 2}), nodes) == {}
    # The recorder's reader matched the controller's writer, but the writer has not matched it yet: a sample
    # written now would never reach the recording.
    assert unmatched_endpoints(loop({"/joint_states": 2}, {"/arm/current/feedback": 1}), nodes) == \
        {"lqr_pid /arm/current/feedback": "1 of 2 readers"}
    assert unmatched_endpoints(loop({}, {"/arm/current/feedback": 2}), nodes) == \
        {"sim /joint_states": "0 of 2 readers"}
    # The other side: the sim's writer has matched the recorder, the recorder's reader not yet the writer.
    assert unmatched_endpoints(loop({"/joint_states": 2}, {"/arm/current/feedback": 2},
                                    {"/arm/current/feedback": 1}), nodes) == \
        {"recorder /joint_states": "0 of 1 writers"}
    # Readers of nodes not in the run (a user's `ros2 topic echo`) are not waited for, and extra matches
    # are no fault.
    assert unmatched_endpoints(loop({"/joint_states": 5}, {"/arm/current/feedback": 2}), nodes) == {}
    # A node whose announcement has not arrived holds nobody to its endpoints (the announcement rule waits).
    assert unmatched_endpoints(loop({"/joint_states": 1}, {"/arm/current/feedback": 1}), ["sim", "lqr_pid"]) == {}
    # A node that does not report its matches (not built on our node runtime) is not held to them.
    silent = loop({"/joint_states": 2}, None)
    silent["lqr_pid"].matched_writers = None
    assert unmatched_endpoints(silent, nodes) == {}


def test_the_protocols_names_and_what_counts_as_machinery():
    from arm_common import readiness
    assert (READY_TOPIC, PUBLISHES_KEY, SUBSCRIBES_KEY, MATCHED_KEY, MATCHED_WRITERS_KEY) == \
        ("/arm/ready", "publishes", "subscribes", "matched_readers", "matched_writers")
    assert readiness.MACHINERY == ("/rosout", "/parameter_events", "/arm/ready")
    assert subscribes_value(["/parameter_events", "/arm/ready", "/clock"]) == "/clock"
    assert matched_value({"/rosout": 1, "/parameter_events": 2, "/b": 3, "/a": 0}) == "/a=0,/b=3"


def test_match_counts_that_are_not_whole_numbers_are_left_out():
    from arm_common.readiness import parse_matched
    assert parse_matched("/a=2,/b=x,/c=-1,nothing,,/d=10") == {"/a": 2, "/d": 10}
    assert parse_matched("") == {}


def test_an_empty_announcement_publishes_and_reads_nothing_and_reports_no_matches():
    ann = parse_announcement({})
    assert ann == Announcement() and ann.publishes == set() and ann.subscribes == Counter()
    assert ann.matched is None and ann.matched_writers is None
    assert parse_announcement({MATCHED_WRITERS_KEY: ""}).matched_writers == {}


def test_a_topic_read_by_two_readers_of_a_node_needs_each_declared_writer_matched_twice():
    announced = {"sim": Announcement({"/joint_states"}, Counter(), {"/joint_states": 2}, {}),
                 "viewer": Announcement(set(), Counter({"/joint_states": 2}), {}, {"/joint_states": 1})}
    assert unmatched_endpoints(announced, ["sim", "viewer"]) == {"viewer /joint_states": "1 of 2 writers"}
    announced["viewer"].matched_writers["/joint_states"] = 2
    assert unmatched_endpoints(announced, ["sim", "viewer"]) == {}


def test_the_recorder_waits_for_the_declared_writers_of_every_recorded_topic():
    assert unmatched(ANNOUNCED, NODES, {"/diagnostics": 2, "/clock": 0}) == {"/clock": (0, 1)}
    assert unmatched({}, ["sim"], {"/clock": 0}) == {"sim": "not announced"}
    assert unmatched(ANNOUNCED, [], {"/clock": 0}) == {}


def test_a_reader_of_a_topic_two_nodes_publish_waits_for_both_writers():
    announced = {**ANNOUNCED, "recorder": Announcement(set(), Counter({"/diagnostics": 1}), {}, {"/diagnostics": 1})}
    assert unmatched_endpoints(announced, [*NODES, "recorder"]) == {"recorder /diagnostics": "1 of 2 writers"}


def test_a_count_is_what_follows_the_last_equals_sign():
    from arm_common.readiness import parse_matched
    assert parse_matched("/odd=name=3") == {"/odd=name": 3}


def test_the_loop_is_open_while_a_topic_one_node_reads_has_no_announced_writer():
    sim = Announcement({"/joint_states"}, Counter({"/arm/motor_command": 1}))
    driver = Announcement({"/arm/motor_command"}, Counter({"/joint_states": 1, "/arm/current/feedback": 1}))
    assert open_inputs({"sim": sim}) == {"sim /arm/motor_command": "no writer announced"}
    assert open_inputs({"sim": sim, "current_driver": driver}) == {
        "current_driver /arm/current/feedback": "no writer announced"}
    controller = Announcement({"/arm/current/feedback"}, Counter({"/joint_states": 1}))
    assert open_inputs({"sim": sim, "current_driver": driver, "lqr_pid": controller}) == {}


def test_an_observer_is_not_held_to_writers_of_what_it_reads():
    recorder = Announcement(set(), Counter({"/arm/markers": 1, "/clock": 1}))
    sim = Announcement({"/clock"}, Counter())
    assert open_inputs({"sim": sim, "recorder": recorder}, observers=("recorder",)) == {}
    assert open_inputs({"sim": sim, "recorder": recorder}) == {"recorder /arm/markers": "no writer announced"}
