"""The one reader of every recording (arm_recording.bag_stream): messages in log-time order across chunks and
files, against a full sort of everything (the oracle); a time slice against a filter of the whole; a chunk
outside the slice never decompressed; the records and topics it meets; a killed file up to its last chunk."""
import random
import shutil
import struct

import pytest
import yaml

from arm_recording.bag_stream import BagStream, RecordedTopic, bag_files, bag_information
from arm_recording.bag_writer import BagWriter
from arm_recording.qos_profiles import qos_profiles_yaml
from known_bags import STRING_DEF, hand_made, small_chunked_bag, string

mcap_writer = pytest.importorskip("mcap.writer")


def shuffled_file(folder, times, seed=1):
    """Our writer's file of one message a log time, ten a chunk, out of order within each chunk (the chunks start in
    order, as a recorder's do); each message's data starts with its log time."""
    rng = random.Random(seed)
    w = BagWriter(folder, 64 * 1024)
    w.add_topic("/a", "std_msgs/msg/String", qos_profiles_yaml())
    for block in range(0, len(times), 10):
        part = times[block:block + 10]
        rng.shuffle(part)
        for t in part:
            w.write("/a", t.to_bytes(8, "little") + bytes(40), t, t)
        w.flush()
    w.close()
    return w.mcap_path


def chunk_offsets(data: bytes) -> list[int]:
    """The offsets of the top-level Chunk records of an MCAP file (walked by opcode and length)."""
    offset, out = 8, []
    while offset < len(data):
        opcode, length = struct.unpack_from("<BQ", data, offset)
        if opcode == 0x06:
            out.append(offset)
        if opcode == 0x02:
            return out
        offset += 9 + length
    return out


def test_messages_come_in_log_time_order_though_a_chunk_holds_them_out_of_order(tmp_path):
    times = list(range(1000, 1300))
    path = shuffled_file(tmp_path / "x", list(times))
    assert len(chunk_offsets(path.read_bytes())) == 30
    got = list(BagStream(path))
    assert [t for t, _, _ in got] == times
    assert all(int.from_bytes(data[:8], "little") == t and topic == "/a" for t, topic, data in got)


def split_bag(tmp_path, name="split"):
    """A bag directory of two files made by our writer, listed in metadata.yaml (as a split recording is)."""
    folder = tmp_path / name
    folder.mkdir()
    for k in range(2):
        w = BagWriter(tmp_path / f"part{k}", 1024)
        w.add_topic("/a", "std_msgs/msg/String", qos_profiles_yaml())
        for i in range(100):
            w.write("/a", bytes([k, i]) * 10, 1000 * k + 2 * i + k, 0)   # interleaved: file 1 at odd times
        w.close()
        shutil.move(w.mcap_path, folder / f"{name}_{k}.mcap")
    info = {"storage_identifier": "mcap", "relative_file_paths": [f"{name}_0.mcap", f"{name}_1.mcap"]}
    (folder / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}))
    return folder


def test_the_files_of_a_bag_are_merged_in_log_time_order(tmp_path):
    folder = split_bag(tmp_path)
    got = list(BagStream(folder))
    expected = sorted([(1000 * k + 2 * i + k, "/a", bytes([k, i]) * 10) for k in range(2) for i in range(100)])
    assert got == expected and len(got) == 200
    stream = BagStream(folder)
    assert stream.files == [folder / "split_0.mcap", folder / "split_1.mcap"]


def test_equal_log_times_keep_the_file_order(tmp_path):
    w = BagWriter(tmp_path / "same", 1024)
    w.add_topic("/a", "std_msgs/msg/String", qos_profiles_yaml())
    w.add_topic("/b", "std_msgs/msg/String", qos_profiles_yaml())
    for i in range(60):
        w.write("/b" if i % 2 else "/a", bytes([i]) * 30, 5000 + i // 3, 0)
    w.close()
    got = list(BagStream(w.mcap_path))
    assert got == [(5000 + i // 3, "/b" if i % 2 else "/a", bytes([i]) * 30) for i in range(60)]


def test_a_time_slice_keeps_both_ends_and_reads_as_the_whole_filtered(tmp_path):
    writer = small_chunked_bag(tmp_path)
    everything = list(BagStream(writer.bag_dir))
    for start, end in ((1100, 1200), (1000, 1000), (5400, 5498), (5499, 10**12), (0, 999)):
        got = list(BagStream(writer.bag_dir, start_ns=start, end_ns=end))
        assert got == [m for m in everything if start <= m[0] <= end]
    assert list(BagStream(writer.bag_dir, start_ns=5300)) == [m for m in everything if m[0] >= 5300]
    assert list(BagStream(writer.bag_dir, end_ns=1001)) == [m for m in everything if m[0] <= 1001]


def test_a_chunk_outside_the_slice_is_not_decompressed(tmp_path):
    """A damaged chunk at the start: read whole, the file ends there; sliced past it, nothing is missing."""
    path = shuffled_file(tmp_path / "x", list(range(1000, 1300)))
    data = bytearray(path.read_bytes())
    first_chunk = chunk_offsets(bytes(data))[0]
    data[first_chunk + 9 + 60] ^= 0xFF                  # inside its compressed records
    path.write_bytes(bytes(data))
    whole = BagStream(path)
    assert list(whole) == [] and "unreadable record" in whole.truncation_reason
    late = BagStream(path, start_ns=1250)
    assert [t for t, _, _ in late] == list(range(1250, 1300)) and late.truncation_reason == ""


def test_topics_are_chosen_by_name_or_by_a_test_of_their_description(tmp_path):
    writer = small_chunked_bag(tmp_path)
    by_name = BagStream(writer.bag_dir, topics=["/b"])
    assert {topic for _, topic, _ in by_name} == {"/b"}
    assert set(by_name.topics_seen) == {"/a", "/b"} and by_name.selected("/b") and not by_name.selected("/a")
    by_type = BagStream(writer.bag_dir, topics=lambda t: t.type == "sensor_msgs/msg/JointState")
    assert sum(1 for _ in by_type) == 500
    assert by_type.topics_seen["/a"] == RecordedTopic("/a", "sensor_msgs/msg/JointState", qos_profiles_yaml())
    schema, encoding = by_type.schemas["/b"]
    assert schema.name == "std_msgs/msg/String" and encoding == "cdr"
    assert not by_type.selected("/nowhere")


def test_attachments_and_metadata_records_are_collected_as_they_come(tmp_path):
    writer = small_chunked_bag(tmp_path)
    stream = BagStream(writer.mcap_path)
    assert stream.attachments == [] and stream.metadata == []    # nothing is read before the iteration
    list(stream)
    assert [(a.name, a.data, a.file) for a in stream.attachments] == [("scenario.yaml", b"duration: 1",
                                                                       writer.mcap_path)]
    assert stream.metadata_named("parameters") == [{"k": "v"}]
    assert [r.name for r in stream.metadata] == ["parameters", "rosbag2"]


def test_a_killed_file_is_read_to_its_last_chunk_and_says_why(tmp_path):
    writer = small_chunked_bag(tmp_path)
    whole = list(BagStream(writer.mcap_path))
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(writer.mcap_path.read_bytes()[:6000])
    stream = BagStream(cut)
    got = list(stream)
    assert 0 < len(got) < len(whole) and got == whole[:len(got)]
    assert stream.truncation_reason.startswith("cut.mcap: file ends inside a")


def test_a_message_before_its_channel_is_counted_not_read(tmp_path):
    path = tmp_path / "orphan.mcap"
    with open(path, "wb") as f:
        w = mcap_writer.Writer(f, use_chunking=False)
        w.start()
        w.add_message(7, log_time=1, data=b"x", publish_time=1)
        w.add_message(7, log_time=2, data=b"y", publish_time=2)
        w.finish()
    stream = BagStream(path)
    assert list(stream) == [] and stream.orphans == {7: 2}


def test_no_bag_there_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match=f"^no bag at {tmp_path / 'nothing'}$"):
        BagStream(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="no .mcap files in"):
        BagStream(tmp_path / "empty")


def test_a_bag_directory_lists_its_files_by_metadata_then_by_index(tmp_path):
    folder = split_bag(tmp_path, "b")
    (folder / "b_10.mcap").write_bytes((folder / "b_1.mcap").read_bytes())   # not listed yet: last
    files, info = bag_files(folder)
    assert files == [folder / "b_0.mcap", folder / "b_1.mcap", folder / "b_10.mcap"]
    assert info["relative_file_paths"] == ["b_0.mcap", "b_1.mcap"]
    (folder / "metadata.yaml").unlink()
    (folder / "b_2.mcap").write_bytes(b"")
    assert [f.name for f in bag_files(folder)[0]] == ["b_0.mcap", "b_1.mcap", "b_2.mcap", "b_10.mcap"]
    assert bag_information(folder / "metadata.yaml") is None
    (folder / "metadata.yaml").write_text("- a list\n")
    with pytest.raises(ValueError, match="is not a rosbag2 metadata.yaml"):
        bag_information(folder / "metadata.yaml")


def test_a_bags_files_follow_its_metadata_then_their_index(tmp_path):
    bag = tmp_path / "b"
    bag.mkdir()
    for name in ("b_10.mcap", "b_2.mcap", "b_1.mcap", "other.mcap"):
        hand_made(bag / name, lambda w: None)
    assert [p.name for p in bag_files(bag)[0]] == ["other.mcap", "b_1.mcap", "b_2.mcap", "b_10.mcap"]
    meta = {"rosbag2_bagfile_information": {"relative_file_paths": ["sub/b_2.mcap", "b_10.mcap", "gone.mcap", 7, ""],
                                            "storage_identifier": "mcap"}}
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    files, info = bag_files(bag)
    assert [p.name for p in files] == ["b_2.mcap", "b_10.mcap", "other.mcap", "b_1.mcap"]   # listed, then the rest
    assert info == meta["rosbag2_bagfile_information"]
    meta["rosbag2_bagfile_information"]["relative_file_paths"] = ["gone.mcap"]
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    assert [p.name for p in bag_files(bag)[0]] == ["other.mcap", "b_1.mcap", "b_2.mcap", "b_10.mcap"]
    for info, message in (({"storage_identifier": "sqlite3"}, f"{bag}: storage 'sqlite3' is not supported "
                                                                "(only mcap)"),
                          ({"compression_mode": "FILE"}, f"{bag}: file-compressed bags are not supported; "
                                                         "decompress the .mcap.zstd files first")):
        (bag / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}))
        with pytest.raises(ValueError) as err:
            bag_files(bag)
        assert str(err.value) == message
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match=f"^no .mcap files in {tmp_path / 'empty'}$"):
        bag_files(tmp_path / "empty")


@pytest.mark.parametrize("text", ["- a list", "rosbag2_bagfile_information: 7", "a: [unclosed", b"\xff\xfe"])
def test_a_metadata_yaml_that_is_not_rosbag2s_is_refused_naming_it(tmp_path, text):
    (tmp_path / "metadata.yaml").write_bytes(text.encode() if isinstance(text, str) else text)
    hand_made(tmp_path / "x_0.mcap", lambda w: None)
    with pytest.raises(ValueError, match=f"^{tmp_path / 'metadata.yaml'} is not a rosbag2 metadata.yaml: repair it, "
                                         "or move it away to read the .mcap files alone$"):
        BagStream(tmp_path)


def test_a_metadata_yaml_of_something_else_or_nothing_lists_no_files(tmp_path):
    hand_made(tmp_path / "x_0.mcap", lambda w: None)
    for text in ("other: 1\n", ""):
        (tmp_path / "metadata.yaml").write_text(text)
        assert bag_files(tmp_path) == ([tmp_path / "x_0.mcap"], None)


def test_each_cut_file_says_what_it_lacks(tmp_path):
    def build(w):
        w.register_channel("/a", "cdr", w.register_schema("std_msgs/msg/String", "ros2msg", STRING_DEF), {})
        w.add_message(1, log_time=1, data=string("x"), publish_time=0)
    bag = tmp_path / "two"
    bag.mkdir()
    hand_made(bag / "two_0.mcap", build, finish=False)
    hand_made(bag / "two_1.mcap", build, finish=False)
    stream = BagStream(bag)
    assert list(stream) == [(1, "/a", string("x"))] * 2
    assert stream.truncation_reason == "; ".join(
        f"two_{i}.mcap: no footer or summary: file ends after {(bag / f'two_{i}.mcap').stat().st_size} bytes, at a "
        "record boundary (recording stopped uncleanly)" for i in range(2))


def test_the_start_of_time_and_the_end_of_it_are_in_every_slice(tmp_path):
    w = BagWriter(tmp_path / "edge", 1024)
    w.add_topic("/a", "std_msgs/msg/String", qos_profiles_yaml())
    for t in (0, 1, 2**64 - 1):
        w.write("/a", string("x"), t, 0)
    w.close()
    assert [t for t, _, _ in BagStream(w.mcap_path)] == [0, 1, 2**64 - 1]
    assert [t for t, _, _ in BagStream(w.mcap_path, start_ns=1)] == [1, 2**64 - 1]


def test_chunks_that_overlap_in_time_are_merged(tmp_path):
    """A chunk that starts before the last one ends: its messages go between that one's."""
    w = BagWriter(tmp_path / "overlap", 64 * 1024)
    w.add_topic("/a", "std_msgs/msg/String", qos_profiles_yaml())
    for block in ((5, 20), (10, 30), (25, 26)):
        for t in block:
            w.write("/a", string(str(t)), t, 0)
        w.flush()
    w.close()
    assert [t for t, _, _ in BagStream(w.mcap_path)] == [5, 10, 20, 25, 26, 30]


def test_a_channel_without_schema_or_hash_is_a_topic_of_no_type(tmp_path):
    def build(w):
        w.register_channel("/bare", "cdr", 0, {})
        w.add_message(1, log_time=3, data=b"x", publish_time=0)
    stream = BagStream(hand_made(tmp_path / "bare.mcap", build))
    assert list(stream) == [(3, "/bare", b"x")]
    assert stream.topics_seen["/bare"] == RecordedTopic("/bare", "", "") and stream.hashes == {"/bare": ""}
    writer = small_chunked_bag(tmp_path)
    ours = BagStream(writer.bag_dir)
    list(ours)
    assert ours.hashes["/a"].startswith("RIHS01_") and len(ours.hashes["/a"]) == 7 + 64


def test_what_a_stream_gives_cannot_be_changed(tmp_path):
    import dataclasses
    from arm_recording.bag_stream import Attachment, MetadataRecord
    for record in (RecordedTopic("/a", "t", ""), Attachment("n", "m", b"", 0, 0, tmp_path),
                   MetadataRecord("n", {}, tmp_path)):
        with pytest.raises(dataclasses.FrozenInstanceError):
            record.name = "other"


def test_a_sqlite3_bag_streams_with_its_topics_and_description(tmp_path):
    rosbag2 = pytest.importorskip("rosbags.rosbag2")
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    with rosbag2.Writer(tmp_path / "db", version=9, storage_plugin=rosbag2.StoragePlugin.SQLITE3) as writer:
        a = writer.add_connection("/a", "std_msgs/msg/String", typestore=store)
        b = writer.add_connection("/b", "std_msgs/msg/String", typestore=store)
        for t in range(10, 15):
            writer.write(a if t % 2 else b, t, string(str(t)))
    stream = BagStream(tmp_path / "db")
    assert stream.sqlite and stream.files == sorted((tmp_path / "db").glob("*.db3")) and len(stream.files) == 1
    assert stream.info["storage_identifier"] == "sqlite3"
    assert list(stream) == [(t, "/a" if t % 2 else "/b", string(str(t))) for t in range(10, 15)]
    assert stream.topics_seen["/a"].type == "std_msgs/msg/String"
    assert [t for t, _, _ in BagStream(tmp_path / "db", start_ns=11, end_ns=13)] == [11, 12, 13]
    assert [t for t, _, _ in BagStream(tmp_path / "db", topics=["/a"])] == [11, 13]
    assert list(BagStream(tmp_path / "db", topics=[])) == []
    assert [t for t, _, _ in BagStream(stream.files[0], end_ns=10)] == [10]      # the .db3 file itself
