"""`arm play`'s decisions without ROS: the publisher QoS a recorded topic gets, and when each message is due."""
import pytest

from arm_common import cdr
from arm_recording.bag_writer import qos_profiles_yaml
from arm_recording.playback import DEFAULT_DEPTH, PlaybackQos, due_times, offered_qos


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


def test_arm_play_refuses_a_bad_rate_and_a_missing_recording_in_one_line(tmp_path, capsys):
    from arm_bringup.cli import main
    (tmp_path / "bag").mkdir()
    assert main(["play", str(tmp_path / "nothing")]) == 2
    assert main(["play", str(tmp_path / "bag"), "--rate", "0"]) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 2 and "no recording" in lines[0] and "--rate = 0.0 is invalid" in lines[1]



def test_a_sqlite3_bag_is_replayed_too(tmp_path):
    """rosbag2's sqlite3 storage (.db3), written by rosbags: its messages, types and QoS as `arm play` reads them."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    from arm_recording.bag_reader import raw_messages
    store = get_typestore(Stores.ROS2_JAZZY)
    never = QosTime(sec=0, nsec=0)
    latched = Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, never, never,
                  QosLiveliness.AUTOMATIC, never, False)
    clocks = [cdr.encode_clock(t) for t in (0, 1_000_000, 2_000_000)]
    with Writer(tmp_path / "db3", version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        clock = writer.add_connection("/clock", "rosgraph_msgs/msg/Clock", typestore=store)
        design = writer.add_connection("/arm/controller_design", "std_msgs/msg/String", typestore=store,
                                       offered_qos_profiles=[latched])
        text = store.serialize_cdr(store.types["std_msgs/msg/String"](data="{}"), "std_msgs/msg/String")
        writer.write(design, 5, bytes(text))
        for i, raw in enumerate(clocks):
            writer.write(clock, 10 + i, raw)
    assert any((tmp_path / "db3").glob("*.db3"))
    topics, messages, truncated = raw_messages(tmp_path / "db3")
    assert truncated == "" and topics["/clock"].type == "rosgraph_msgs/msg/Clock"
    assert offered_qos(topics["/arm/controller_design"].offered_qos_profiles) == \
        PlaybackQos("reliable", "transient_local", "keep_last", 1)
    assert [(topic, data) for _, topic, data in messages] == \
        [("/arm/controller_design", bytes(text))] + [("/clock", raw) for raw in clocks]
    assert due_times(messages, 1.0) == [0.0, 0.0, 0.001, 0.002]
