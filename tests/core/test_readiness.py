"""The recorder's readiness rule (arm_common.readiness), without ROS."""
from arm_common.readiness import READY_TOPIC, expected_writers, parse_publishes, publishes_value, unmatched

NODES = ["sim", "lqr_pid", "current_driver"]
ANNOUNCED = {"sim": {"/clock", "/joint_states", "/diagnostics"}, "lqr_pid": {"/arm/current/feedback"},
             "current_driver": {"/arm/motor_current", "/diagnostics"}}


def test_the_announcement_lists_the_nodes_own_topics_and_reads_back():
    value = publishes_value(["/rosout", "/joint_states", "/parameter_events", READY_TOPIC, "/clock", "/clock"])
    assert value == "/clock,/joint_states"
    assert parse_publishes(value) == {"/clock", "/joint_states"} and parse_publishes("") == set()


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
