"""When the recorder may announce itself ready (arm_recording.ready_gate), without ROS."""
from collections import Counter

from arm_common.readiness import Announcement
from arm_recording.ready_gate import WARN_AFTER_S, ReadyGate, ready_line

SIM = Announcement(publishes={"/clock", "/joint_states", "/diagnostics"}, subscribes=Counter({"/arm/motor_current": 1}))
DRIVER = Announcement(publishes={"/arm/motor_current", "/diagnostics"})


def test_it_waits_from_its_build_until_every_node_announced_and_every_writer_matched():
    gate = ReadyGate({"sim", "current_driver"})
    assert not gate.waiting and not gate.overdue(1e9)
    gate.start(10.0)
    assert gate.waiting and gate.waiting_since == 10.0
    matched = {"/clock": 1, "/joint_states": 1, "/diagnostics": 1, "/arm/motor_current": 0}
    assert gate.missing(matched) == {"current_driver": "not announced", "sim": "not announced"}
    gate.on_announced("sim", SIM)
    gate.on_announced("current_driver", DRIVER)
    # Two nodes publish /diagnostics: the recorder's reader must have matched both.
    assert gate.missing(matched) == {"/diagnostics": (1, 2), "/arm/motor_current": (0, 1)}
    assert gate.waiting
    assert gate.missing({**matched, "/diagnostics": 2, "/arm/motor_current": 1}) == {}
    assert not gate.waiting                            # announced: it waits no more


def test_the_nodes_it_waits_for_are_the_ones_it_was_given():
    gate = ReadyGate(["sim"])
    gate.start(0.0)
    gate.on_announced("sim", SIM)
    gate.on_announced("stranger", DRIVER)              # another participant's announcement holds nothing
    assert gate.nodes == ["sim"] and gate.missing({"/clock": 1, "/joint_states": 1, "/diagnostics": 1}) == {}


def test_it_says_what_it_waits_for_only_after_a_while():
    gate = ReadyGate(["sim"])
    gate.start(100.0)
    assert not gate.overdue(100.0 + WARN_AFTER_S)
    assert gate.overdue(100.0 + WARN_AFTER_S + 0.01)


def test_the_ready_line_names_the_matched_topics():
    assert ready_line({"/clock": 1, "/arm/drive": 0, "/diagnostics": 2}) == \
        "ready: writers matched /clock=1, /diagnostics=2"
