"""`arm play`'s decisions without ROS: the publisher QoS a recorded topic gets, and when each message is due."""
import pytest

from arm_common import cdr
from arm_recording.bag_writer import qos_profiles_yaml
import itertools

from arm_recording.replay_timing import CLOCK_TOPIC, DEFAULT_DEPTH, PlaybackQos, offered_qos, paced


def test_offered_qos_keeps_what_the_recording_offered():
    latched = qos_profiles_yaml(reliability="reliable", durability="transient_local", depth=1)
    assert offered_qos(latched) == PlaybackQos("reliable", "transient_local", "keep_last", 1)
    assert offered_qos(qos_profiles_yaml(reliability="best_effort", depth=5)).reliability == "best_effort"


def test_offered_qos_reads_the_enum_numbers_of_older_bags_and_defaults_for_the_rest():
    numbers = "- history: 1\n  depth: 7\n  reliability: 2\n  durability: 1\n"
    assert offered_qos(numbers) == PlaybackQos("best_effort", "transient_local", "keep_last", 7)
    for unknown in ("", "not: [yaml", "- {}", "[]"):
        assert offered_qos(unknown) == PlaybackQos("reliable", "volatile", "keep_last", DEFAULT_DEPTH)
    assert offered_qos("- depth: 0\n").depth == DEFAULT_DEPTH   # 0 (the system default) is no depth


def clock(t_ns):
    return (0, "/clock", cdr.encode_clock(t_ns))


def due_times(messages, rate):
    """The due times `arm play` gives a recording: by its clock when it has one."""
    return [due for due, _, _ in paced(messages, rate, by_clock=any(t == CLOCK_TOPIC for _, t, _ in messages))]


def test_paced_hands_each_message_on_as_it_comes_with_its_topic_and_bytes():
    endless = ((i * 1_000_000_000, f"/t{i % 2}", bytes([i % 256])) for i in itertools.count(3))
    first = list(itertools.islice(paced(endless, 2.0, by_clock=False), 3))   # never reads the whole recording
    assert first == [(0.0, "/t1", b"\x03"), (0.5, "/t0", b"\x04"), (1.0, "/t1", b"\x05")]
    ticks = ((0, "/clock", cdr.encode_clock(t)) for t in itertools.count(0, 10**9))
    assert [d for d, _, _ in itertools.islice(paced(ticks, 1.0, by_clock=True), 3)] == [0.0, 1.0, 2.0]


def test_a_clock_topic_is_ignored_when_the_pace_is_the_log_time():
    messages = [(0, "/clock", cdr.encode_clock(9_000_000_000)), (2_000_000_000, "/a", b"")]
    assert [d for d, _, _ in paced(messages, 1.0, by_clock=False)] == [0.0, 2.0]


def test_due_times_follow_the_recorded_clock_at_the_rate():
    state = (0, "/joint_states", b"")
    # log times are when the recorder got them (here all at once): the pace is the simulated clock
    messages = [state, clock(1_000_000_000), state, clock(1_500_000_000), state, clock(3_000_000_000)]
    assert due_times(messages, 1.0) == [0.0, 0.0, 0.0, 0.5, 0.5, 2.0]
    assert due_times(messages, 2.0) == [0.0, 0.0, 0.0, 0.25, 0.25, 1.0]


def test_due_times_without_a_clock_follow_the_log_time():
    messages = [(5_000_000_000, "/a", b""), (6_000_000_000, "/b", b""), (8_000_000_000, "/a", b"")]
    assert due_times(messages, 0.5) == [0.0, 2.0, 6.0]
    assert due_times([], 1.0) == []


@pytest.mark.parametrize("rate", [0.0, -1.0, float("nan")])
def test_a_rate_that_is_not_positive_is_refused(rate):
    with pytest.raises(ValueError, match="rate"):
        due_times([clock(0)], rate)


def test_offered_qos_takes_the_first_profile_and_each_policy_it_knows():
    two = "- history: keep_all\n  depth: 3\n  reliability: best_effort\n  durability: transient_local\n" \
          "- history: keep_last\n  depth: 9\n  reliability: reliable\n  durability: volatile\n"
    assert offered_qos(two) == PlaybackQos("best_effort", "transient_local", "keep_all", 3)
    assert offered_qos("- history: 2\n  reliability: 1\n  durability: 2\n") == PlaybackQos(
        "reliable", "volatile", "keep_all", DEFAULT_DEPTH)
    odd = "- history: unknown\n  depth: '5'\n  reliability: system_default\n  durability: 3\n"
    assert offered_qos(odd) == PlaybackQos("reliable", "volatile", "keep_last", DEFAULT_DEPTH)
    assert offered_qos("- depth: -2\n").depth == DEFAULT_DEPTH and offered_qos("- depth: 1\n").depth == 1
    assert offered_qos("- 7\n") == offered_qos("{a: 1}") == PlaybackQos()
    assert PlaybackQos() == PlaybackQos("reliable", "volatile", "keep_last", 10) and DEFAULT_DEPTH == 10


def test_before_the_first_clock_a_message_is_due_at_once_and_a_damaged_clock_keeps_the_time():
    state = (0, "/joint_states", b"")
    messages = [state, clock(2_000_000_000), state, (0, "/clock", b"\x00\x01"), state, clock(2_400_000_000), state]
    assert due_times(messages, 1.0) == pytest.approx([0.0, 0.0, 0.0, 0.0, 0.0, 0.4, 0.4])
    assert due_times([(0, "/clock", b"bad"), clock(5), clock(1_000_000_005)], 1.0) == pytest.approx([0.0, 0.0, 1.0])


def test_a_bad_rate_is_refused_naming_it():
    with pytest.raises(ValueError, match=r"^rate = 0.0 is invalid: allowed > 0$"):
        due_times([], 0.0)
    assert due_times([(7, "/a", b"")], 1e-3) == [0.0]


@pytest.mark.parametrize("field, values", [
    ("reliability", {"reliable": "reliable", "best_effort": "best_effort", 1: "reliable", 2: "best_effort"}),
    ("durability", {"transient_local": "transient_local", "volatile": "volatile", 1: "transient_local",
                    2: "volatile"}),
    ("history", {"keep_last": "keep_last", "keep_all": "keep_all", 1: "keep_last", 2: "keep_all"})])
def test_each_policy_by_its_word_and_by_its_rmw_value(field, values):
    # rmw's enums: reliability 1 reliable, 2 best effort; durability 1 transient local, 2 volatile; history
    # 1 keep last, 2 keep all.
    for given, expected in values.items():
        assert getattr(offered_qos(f"- {field}: {given}\n"), field) == expected, given


def test_a_playback_qos_is_a_value():
    import dataclasses
    qos = PlaybackQos()
    with pytest.raises(dataclasses.FrozenInstanceError):
        qos.depth = 1
    assert hash(qos) == hash(PlaybackQos("reliable", "volatile", "keep_last", DEFAULT_DEPTH))
