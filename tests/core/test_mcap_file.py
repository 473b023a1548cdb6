"""Our MCAP writer against mcap's own readers (both the indexed one, CRCs checked, and the streaming one) and
rosbags: every message, each channel's index, the time window, attachments, metadata and statistics."""
import struct
import zlib

import pytest

from arm_recording.bag_writer import BagWriter, qos_profiles_yaml
from arm_recording.mcap_file import MAGIC

mcap_reader = pytest.importorskip("mcap.reader")

STRING = b"\x00\x01\x00\x00\x02\x00\x00\x00x\x00"   # std_msgs/String "x" as CDR


def small_chunked_bag(tmp_path):
    """500 messages on /a, a topic added mid-run with 299 more, chunks of 2 KiB, an attachment and metadata."""
    writer = BagWriter(tmp_path / "bag", 2048)
    writer.add_topic("/a", "sensor_msgs/msg/JointState", qos_profiles_yaml())
    writer.add_attachment("scenario.yaml", "text/yaml", b"duration: 1")
    for i in range(500):
        writer.write("/a", bytes([i % 256]) * 100, 1000 + i, 2000 + i, sequence=i)
        if i == 200:
            writer.add_topic("/b", "std_msgs/msg/String", qos_profiles_yaml())
        if i > 200:
            writer.write("/b", STRING, 5000 + i, 5000 + i)
    writer.add_metadata("parameters", {"k": "v"})
    writer.close()
    return writer


def test_the_indexed_reader_finds_every_message_by_channel_and_time(tmp_path):
    writer = small_chunked_bag(tmp_path)
    with open(writer.mcap_path, "rb") as f:
        reader = mcap_reader.SeekingReader(f, validate_crcs=True)
        summary = reader.get_summary()
        stats = summary.statistics
        assert (stats.message_count, stats.channel_count, stats.schema_count) == (799, 2, 2)
        assert dict(stats.channel_message_counts) == {1: 500, 2: 299}
        assert (stats.message_start_time, stats.message_end_time) == (1000, 5499)
        assert stats.chunk_count == len(summary.chunk_indexes) > 10
        messages = [m for _, _, m in reader.iter_messages()]
        assert len(messages) == 799 and [m.log_time for m in messages] == sorted(m.log_time for m in messages)
        first = messages[0]
        assert (first.log_time, first.publish_time, first.sequence, first.data) == (1000, 2000, 0, bytes(100))
        assert [m.data for _, _, m in reader.iter_messages(topics=["/b"])] == [STRING] * 299
        assert len(list(reader.iter_messages(starting_at=1100, ending_before=1200))) == 100
        assert [(a.name, a.data) for a in reader.iter_attachments()] == [("scenario.yaml", b"duration: 1")]
        assert [m.name for m in reader.iter_metadata()] == ["parameters", "rosbag2"]


def test_the_streaming_reader_and_rosbags_read_it_whole(tmp_path):
    writer = small_chunked_bag(tmp_path)
    with open(writer.mcap_path, "rb") as f:
        assert len(list(mcap_reader.NonSeekingReader(f, validate_crcs=True).iter_messages())) == 799
    highlevel = pytest.importorskip("rosbags.highlevel")
    with highlevel.AnyReader([writer.bag_dir]) as reader:
        assert reader.message_count == 799 and sum(1 for _ in reader.messages()) == 799


def test_the_file_starts_and_ends_with_the_magic_and_a_footer_whose_crc_holds(tmp_path):
    data = small_chunked_bag(tmp_path).mcap_path.read_bytes()
    assert data.startswith(MAGIC) and data.endswith(MAGIC)
    footer = data[-len(MAGIC) - 29:-len(MAGIC)]
    opcode, length, summary_start, offsets_start, crc = struct.unpack("<BQQQI", footer)
    assert (opcode, length) == (0x02, 20) and summary_start < offsets_start < len(data)
    assert zlib.crc32(data[summary_start:-len(MAGIC) - 4]) == crc
