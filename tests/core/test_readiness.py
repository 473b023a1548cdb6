"""The start-up readiness rules (arm_common.readiness), without ROS: the recorder's readers, every writer."""
from collections import Counter

from arm_common.readiness import (MATCHED_KEY, MATCHED_WRITERS_KEY, PUBLISHES_KEY, READY_TOPIC, SUBSCRIBES_KEY, Announcement,
                                  expected_writers, matched_value, parse_announcement, parse_publishes,
                                  publishes_value, subscribes_value, unmatched, unmatched_endpoints)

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
