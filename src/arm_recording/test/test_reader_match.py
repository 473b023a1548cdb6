"""When `arm play` starts (arm_recording.reader_match), without ROS: after the discovery time, once every writer
has matched the readers the graph shows, or at the time-out; and the line that says what it found."""
from arm_recording import reader_match as rm

READERS = {"/joint_states": 1, "/clock": 2, "/arm/markers": 0}


def test_unmatched_topics_are_those_whose_writer_matched_fewer_readers_than_the_graph_shows():
    assert rm.unmatched(READERS, {"/joint_states": 1, "/clock": 1}) == {"/clock": (1, 2)}
    assert rm.unmatched(READERS, {}) == {"/clock": (0, 2), "/joint_states": (0, 1)}
    assert rm.unmatched(READERS, {"/joint_states": 3, "/clock": 2}) == {}   # more matched than seen: no wait


def test_playback_waits_the_discovery_time_even_with_nothing_to_match():
    assert not rm.may_start(rm.DISCOVERY_S - 0.01, {}, {})
    assert rm.may_start(rm.DISCOVERY_S, {}, {})
    assert rm.DISCOVERY_S == 3.5 and rm.TIMEOUT_S == 10.0


def test_then_it_waits_until_every_reader_there_is_matched_or_the_time_out():
    half = {"/joint_states": 1, "/clock": 1}
    assert not rm.may_start(5.0, READERS, half)
    assert rm.may_start(5.0, READERS, {**half, "/clock": 2})
    assert not rm.may_start(9.99, READERS, half, timeout_s=10.0)
    assert rm.may_start(10.0, READERS, half, timeout_s=10.0)


def test_a_time_out_shorter_than_the_discovery_time_caps_it():
    assert rm.may_start(0.3, {}, {}, timeout_s=0.3)
    assert not rm.may_start(0.2, {}, {}, timeout_s=0.3)
    assert rm.may_start(0.2, {"/a": 1}, {"/a": 1}, timeout_s=0.2)


def test_the_summary_says_how_many_readers_it_matched_on_which_topics():
    assert rm.summary(READERS, {"/joint_states": 1, "/clock": 2}, 1.234) == (
        "matched 3 readers on 2 topics in 1.2 s: /clock (2), /joint_states (1)")
    assert rm.summary({"/joint_states": 1}, {"/joint_states": 1}, 1.0) == (
        "matched 1 reader on 1 topic in 1.0 s: /joint_states (1)")
    assert rm.summary({"/a": 0}, {}, 3.55) == "no reader found within 3.5 s; playing to whoever joins"
    assert rm.summary(READERS, {"/joint_states": 1}, 10.0) == (
        "after 10.0 s, readers not matched yet: /clock (0 of 2); playing now")
