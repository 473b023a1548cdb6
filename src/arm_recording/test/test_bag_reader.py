"""Reading a rosbag2 MCAP bag (arm_recording.bag_reader): every message and record of a bag written with known
contents, JointState arrays by stamp, killed and damaged recordings read up to their last complete chunk, and
bags recorded as several files. mcap's own indexed reader is the oracle for what a cut file still holds."""
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("mcap")
pytest.importorskip("rosbags")
from mcap.reader import make_reader  # noqa: E402
from rosbags.highlevel import AnyReader, AnyReaderError  # noqa: E402

from arm_recording.bag_reader import joint_state_arrays, read_bag  # noqa: E402
from arm_recording.readable_part import scan_mcap  # noqa: E402
from known_bags import (STANDARD_JOINTS, STANDARD_TOPICS, check_standard_fields, mcap_file,  # noqa: E402
                        write_standard_bag)


def test_read_bag_reads_every_message_and_record(standard_bag, message_bytes):
    result = read_bag(standard_bag)
    assert not result.truncated and result.truncation_reason == ""
    assert result.undecodable == {}
    assert result.topic_types == STANDARD_TOPICS
    assert result.bag_metadata["message_count"] == sum(map(len, message_bytes.values()))
    for topic, items in message_bytes.items():
        assert [log for log, _ in result.messages[topic]] == [log for log, _, _ in items]
        for (_, _, fields), (_, msg) in zip(items, result.messages[topic]):
            check_standard_fields(topic, msg, fields)
    assert result.attachment("scenario.yaml").data == b"controller: lqr_pid\n"
    assert result.metadata_named("parameters") == [{"Ts": "0.001", "mode": "zoh"}]
    assert len(result.metadata_named("rosbag2")) == 1
    # A bare .mcap file reads the same.
    bare = read_bag(mcap_file(standard_bag))
    assert bare.message_counts == result.message_counts and bare.bag_metadata is None


def test_joint_state_arrays_by_stamp(standard_bag, message_bytes):
    stamps, names, position, velocity, effort = arrays = joint_state_arrays(
        read_bag(standard_bag, topics=["/joint_states"]), "/joint_states")
    expected = [f for _, _, f in message_bytes["/joint_states"]]
    kept = [f for k, f in enumerate(expected) if k != 101]  # k=101 repeats the stamp of k=100
    assert arrays.duplicates == 1
    assert names == STANDARD_JOINTS
    np.testing.assert_array_equal(arrays.stamps_ns, [f["stamp_ns"] for f in kept])
    np.testing.assert_allclose(stamps, [f["stamp_ns"] / 1e9 for f in kept])
    assert position.shape == velocity.shape == effort.shape == (len(kept), len(STANDARD_JOINTS))
    np.testing.assert_array_equal(position, [f["position"] for f in kept])
    np.testing.assert_array_equal(velocity, [f["velocity"] for f in kept])
    for row, f in zip(effort, kept):  # empty effort arrays become NaN rows
        np.testing.assert_array_equal(row, f["effort"] or [np.nan] * len(STANDARD_JOINTS))
    with pytest.raises(KeyError):
        joint_state_arrays(read_bag(standard_bag, topics=["/clock"]), "/joint_states")


def _messages_in_complete_chunks(mcap_path: Path, cut: int) -> int:
    """Messages in the chunks of the full file that end before byte ``cut`` (from its index)."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk
    with open(mcap_path, "rb") as f:
        indexes = make_reader(f).get_summary().chunk_indexes
        total = 0
        for index in indexes:
            if index.chunk_start_offset + index.chunk_length <= cut:
                f.seek(index.chunk_start_offset + 9)  # past the opcode and length
                chunk = Chunk.read(ReadDataStream(f))
                total += sum(isinstance(r, Message) for r in breakup_chunk(chunk))
    return total


def test_truncated_copy_reads_up_to_the_last_complete_chunk(standard_bag, message_bytes, tmp_path):
    full = mcap_file(standard_bag)
    data = full.read_bytes()
    cut = len(data) // 2
    copy_dir = tmp_path / standard_bag.name
    copy_dir.mkdir()
    (copy_dir / full.name).write_bytes(data[:cut])
    (copy_dir / "metadata.yaml").write_bytes((standard_bag / "metadata.yaml").read_bytes())

    result = read_bag(copy_dir)
    assert result.truncated
    assert "ends inside" in result.truncation_reason and full.name in result.truncation_reason
    expected_count = _messages_in_complete_chunks(full, cut)
    assert 0 < sum(result.message_counts.values()) == expected_count
    # What was recovered is, per topic, the start of what was written.
    for topic, items in message_bytes.items():
        got = result.messages[topic]
        assert [log for log, _ in got] == [log for log, _, _ in items[:len(got)]]
    assert result.attachment("scenario.yaml").data == b"controller: lqr_pid\n"

    # rosbags needs the footer: it refuses the truncated file instead of reading part of it.
    with pytest.raises(AnyReaderError, match="magic"):
        with AnyReader([copy_dir]):
            pass


def test_first_metadata_reads_the_record_without_the_messages(standard_bag, tmp_path):
    from arm_recording.bag_reader import first_metadata
    assert first_metadata(standard_bag, "parameters") == {"Ts": "0.001", "mode": "zoh"}
    assert first_metadata(mcap_file(standard_bag), "parameters") == {"Ts": "0.001", "mode": "zoh"}
    assert first_metadata(standard_bag, "no_such_record") is None
    data = mcap_file(standard_bag).read_bytes()        # a killed recording still has its opening records
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) // 2])
    assert first_metadata(cut, "parameters") == {"Ts": "0.001", "mode": "zoh"}


@pytest.mark.parametrize("cut", ["mid_header", "record_boundary", "zero_tail"])
def test_read_bag_reports_each_kind_of_damage(standard_bag, tmp_path, cut):
    data = mcap_file(standard_bag).read_bytes()
    with open(mcap_file(standard_bag), "rb") as f:
        fourth_chunk = make_reader(f).get_summary().chunk_indexes[3]
    boundary = fourth_chunk.chunk_start_offset
    damaged = {"mid_header": data[:boundary + 4],
               "record_boundary": data[:boundary],
               "zero_tail": data[:boundary] + bytes(5000)}[cut]
    path = tmp_path / "damaged.mcap"
    path.write_bytes(damaged)
    with open(path, "rb") as f:
        scan = scan_mcap(f, len(damaged))
    assert not scan.complete and scan.readable_end == boundary
    result = read_bag(path)
    assert result.truncated and result.truncation_reason.startswith("damaged.mcap: ")
    assert sum(result.message_counts.values()) > 0


@pytest.mark.parametrize("data", [b"", b"\x89MCA"])
def test_read_bag_accepts_a_file_killed_before_its_header(tmp_path, data):
    path = tmp_path / "early_0.mcap"
    path.write_bytes(data)
    result = read_bag(path)
    assert result.truncated and "opening magic" in result.truncation_reason
    assert result.messages == {}


def test_read_bag_joins_split_files(tmp_path, message_bytes, prefixes):
    """A directory like a split `ros2 bag record`: <bag>_0.mcap, <bag>_1.mcap, metadata.yaml."""
    first = {t: items[: len(items) // 2] for t, items in message_bytes.items()}
    second = {t: items[len(items) // 2:] for t, items in message_bytes.items()}
    a = write_standard_bag(tmp_path / "split", first, prefixes)
    b = write_standard_bag(tmp_path / "part2" / "split", second, prefixes)
    (a / "split_1.mcap").write_bytes(mcap_file(b).read_bytes())
    info = yaml.safe_load((a / "metadata.yaml").read_text())
    info["rosbag2_bagfile_information"]["relative_file_paths"] = ["split_0.mcap", "split_1.mcap"]
    (a / "metadata.yaml").write_text(yaml.safe_dump(info))

    result = read_bag(a)
    assert [p.name for p in result.files] == ["split_0.mcap", "split_1.mcap"]
    assert not result.truncated
    for topic, items in message_bytes.items():
        assert [log for log, _ in result.messages[topic]] == [log for log, _, _ in items]
    (a / "metadata.yaml").unlink()  # without metadata.yaml the files go by their index
    assert [p.name for p in read_bag(a).files] == ["split_0.mcap", "split_1.mcap"]


# -- what the reader does with each kind of record, file and bag ------------------------------------------------
from arm_common import cdr  # noqa: E402
from arm_recording.bag_reader import JointStateArrays, first_metadata  # noqa: E402
from arm_recording.bag_writer import BagWriter  # noqa: E402
from known_bags import STRING_DEF, hand_made, raw_messages, string  # noqa: E402
from arm_recording.qos_profiles import qos_profiles_yaml  # noqa: E402

def test_what_cannot_be_decoded_is_counted_with_its_first_reason(tmp_path):
    def build(w):
        w.add_message(3, log_time=1, data=b"early", publish_time=1)     # a message before any channel
        w.flush()
        good = w.register_schema("std_msgs/msg/String", "ros2msg", STRING_DEF)
        json_schema = w.register_schema("x/msg/J", "jsonschema", b"{}")
        broken = w.register_schema("x/msg/B", "ros2msg", b"no such type field\n")
        w.register_channel("/s", "cdr", good, {})
        w.register_channel("/j", "json", json_schema, {})
        w.register_channel("/b", "cdr", broken, {})
        for t in range(2):
            w.add_message(1, log_time=10 + t, data=string(f"m{t}") if t == 0 else b"\x00\x01", publish_time=0)
            w.add_message(2, log_time=20 + t, data=b"{}", publish_time=0)
            w.add_message(3, log_time=30 + t, data=b"", publish_time=0)
    bag = read_bag(hand_made(tmp_path / "odd.mcap", build))
    assert [m.data for _, m in bag.messages["/s"]] == ["m0"] and bag.messages["/j"] == bag.messages["/b"] == []
    assert bag.undecodable == {"<channel 3>": 1, "/s": 1, "/j": 2, "/b": 2}
    assert bag.decode_errors["<channel 3>"] == "message before its channel"
    assert bag.decode_errors["/j"] == ("no decoder for message encoding 'json' with schema encoding 'jsonschema' "
                                       "(only cdr + ros2msg)")
    assert bag.decode_errors["/b"].startswith("schema: ")
    assert bag.decode_errors["/s"].split(": ", 1)[0].endswith("Error")
    assert bag.topic_types == {"/s": "std_msgs/msg/String", "/j": "x/msg/J", "/b": "x/msg/B"}


def test_topics_are_decoded_raw_or_left_out_as_asked(tmp_path):
    def build(w):
        s = w.register_schema("std_msgs/msg/String", "ros2msg", STRING_DEF)
        j = w.register_schema("sensor_msgs/msg/JointState", "ros2msg", b"")
        w.register_channel("/a", "cdr", s, {})
        w.register_channel("/b", "cdr", s, {})
        w.register_channel("/state", "cdr", j, {})
        w.register_channel("/orphan", "cdr", 9, {})                     # its schema is not in the file
        for t in (3, 1, 2):
            w.add_message(1, log_time=t, data=string(f"a{t}"), publish_time=0)
            w.add_message(2, log_time=t, data=string(f"b{t}"), publish_time=0)
            w.add_message(3, log_time=t, data=cdr.encode_joint_state(t, ("q",), [1.0]), publish_time=0)
            w.add_message(4, log_time=t, data=b"?", publish_time=0)
    path = hand_made(tmp_path / "t.mcap", build)
    bag = read_bag(path, topics=["/a"], raw_topics=["/b"], raw_types=["sensor_msgs/msg/JointState"])
    assert [(t, m.data) for t, m in bag.messages["/a"]] == [(1, "a1"), (2, "a2"), (3, "a3")]   # by log time
    assert bag.raw["/b"] == [(t, string(f"b{t}")) for t in (1, 2, 3)]
    assert [t for t, _ in bag.raw["/state"]] == [1, 2, 3] and "/orphan" not in bag.messages
    assert bag.topic_types == {"/a": "std_msgs/msg/String", "/b": "std_msgs/msg/String",
                               "/state": "sensor_msgs/msg/JointState"}
    every = read_bag(path, raw_types=["sensor_msgs/msg/JointState"])
    assert every.topic_types["/orphan"] == "" and every.undecodable == {"/orphan": 3}
    assert every.message_counts == {"/a": 3, "/b": 3, "/orphan": 0} and set(every.raw) == {"/state"}


def test_a_bags_records_and_their_lookups(tmp_path):
    with BagWriter(tmp_path / "r") as writer:
        writer.add_metadata("m", {"a": "1"})
        writer.add_metadata("m", {"a": "2"})
        writer.add_attachment("x.yaml", "text/yaml", b"k: v", log_time_ns=4, create_time_ns=3)
    bag = read_bag(tmp_path / "r")
    assert bag.metadata_named("m") == [{"a": "1"}, {"a": "2"}] and bag.metadata_named("none") == []
    assert bag.metadata[0].file == tmp_path / "r" / "r_0.mcap"
    attachment = bag.attachment("x.yaml")
    assert (attachment.media_type, attachment.data, attachment.log_time_ns, attachment.create_time_ns) == (
        "text/yaml", b"k: v", 4, 3)
    with pytest.raises(KeyError, match=f"no attachment 'y' in {tmp_path / 'r'}"):
        bag.attachment("y")
    with pytest.raises(FileNotFoundError, match=f"^no bag at {tmp_path / 'none'}$"):
        read_bag(tmp_path / "none")


def test_several_cut_files_say_each_what_is_missing(tmp_path):
    def build(w):
        w.register_channel("/a", "cdr", w.register_schema("std_msgs/msg/String", "ros2msg", STRING_DEF), {})
        w.add_message(1, log_time=1, data=string("x"), publish_time=0)
    bag = tmp_path / "two"
    bag.mkdir()
    hand_made(bag / "two_0.mcap", build, finish=False)
    hand_made(bag / "two_1.mcap", build, finish=False)
    result = read_bag(bag)
    assert result.truncated and result.truncation_reason == "; ".join(
        f"two_{i}.mcap: no footer or summary: file ends after {(bag / f'two_{i}.mcap').stat().st_size} bytes, at a "
        "record boundary (recording stopped uncleanly)" for i in range(2))
    topics, messages, reason = raw_messages(bag)
    assert reason == result.truncation_reason and messages == [(1, "/a", string("x"))] * 2
    assert topics["/a"].type == "std_msgs/msg/String" and topics["/a"].offered_qos_profiles == ""


def test_undecoded_messages_come_with_their_topics_type_and_qos(tmp_path):
    def build(w):
        w.add_message(7, log_time=0, data=b"lost", publish_time=0)       # no channel: left out
        w.flush()
        w.register_channel("/q", "cdr", w.register_schema("std_msgs/msg/String", "ros2msg", STRING_DEF),
                           {"offered_qos_profiles": qos_profiles_yaml(depth=4)})
        w.register_channel("/n", "cdr", 5, {})
        for t in (2, 1):
            w.add_message(1, log_time=t, data=string(str(t)), publish_time=0)
            w.add_message(2, log_time=t, data=b"n", publish_time=0)
    topics, messages, reason = raw_messages(hand_made(tmp_path / "u.mcap", build))
    assert reason == "" and messages == [(1, "/q", string("1")), (1, "/n", b"n"), (2, "/q", string("2")),
                                         (2, "/n", b"n")]
    assert (topics["/q"].type, topics["/q"].offered_qos_profiles) == ("std_msgs/msg/String", qos_profiles_yaml(depth=4))
    assert topics["/n"].type == ""


def test_joint_states_by_stamp_take_every_name_and_refuse_a_mismatch(tmp_path, prefixes):
    from arm_recording import message_definitions as md
    definition = md.message_definition("sensor_msgs/msg/JointState", prefixes).text.encode()

    def states(*messages):
        def build(w):
            w.register_channel("/js", "cdr", w.register_schema("sensor_msgs/msg/JointState", "ros2msg", definition), {})
            for t, raw in enumerate(messages):
                w.add_message(1, log_time=t, data=raw, publish_time=0)
        return build
    path = hand_made(tmp_path / "j.mcap", states(cdr.encode_joint_state(2, ("b",), [2.0]),
                                                 cdr.encode_joint_state(1, ("a", "b"), [1.0, 1.5]),
                                                 cdr.encode_joint_state(3, ("c",), [3.0])))
    arrays = joint_state_arrays(read_bag(path), "/js")
    assert isinstance(arrays, JointStateArrays) and arrays.names == ["a", "b", "c"]
    assert np.array_equal(arrays.position, [[1.0, 1.5, np.nan], [np.nan, 2.0, np.nan], [np.nan, np.nan, 3.0]],
                          equal_nan=True)
    assert np.isnan(arrays.velocity).all() and arrays.stamps_ns.tolist() == [1, 2, 3] and arrays.duplicates == 0
    stamps, names, *_ = arrays
    assert stamps.tolist() == [1e-9, 2e-9, 3e-9] and names == arrays.names
    with pytest.raises(KeyError, match=r"topic /none is not in .* \(topics: \['/js'\]\)"):
        joint_state_arrays(read_bag(path), "/none")
    bad = cdr.encode_joint_state(5_000_000_007, ("a", "b"), [1.0, 2.0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="^/js at stamp 5000000007 ns: 3 velocity values for 2 joint names$"):
        joint_state_arrays(read_bag(hand_made(tmp_path / "m.mcap", states(bad))), "/js")


def test_the_first_metadata_record_is_found_in_any_file_of_a_bag(tmp_path):
    bag = tmp_path / "f"
    bag.mkdir()
    (bag / "f_0.mcap").write_bytes(MCAP_MAGIC_AND_JUNK)
    hand_made(bag / "f_1.mcap", lambda w: (w.add_metadata("other", {}), w.add_metadata("k", {"v": "1"}),
                                           w.add_metadata("k", {"v": "2"})))
    assert first_metadata(bag, "k") == {"v": "1"} and first_metadata(bag / "f_1.mcap", "k") == {"v": "1"}
    assert first_metadata(bag, "nothing") is None


MCAP_MAGIC_AND_JUNK = b"\x89MCAP0\r\n" + b"\x01" + (5).to_bytes(8, "little") + b"abcde"   # a header of junk
