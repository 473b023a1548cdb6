"""Our MCAP writer against mcap's own readers (both the indexed one, CRCs checked, and the streaming one) and
rosbags: every message, each channel's index, the time window, attachments, metadata and statistics."""
import struct
import zlib

import pytest

from arm_recording.mcap_file import MAGIC
from known_bags import STRING, small_chunked_bag

mcap_reader = pytest.importorskip("mcap.reader")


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


def records_at(data: bytes, start: int, end: int):
    """(opcode, offset, content) of the records in data[start:end], read by the specification: u8 opcode, u64
    length, content."""
    out, at = [], start
    while at < end:
        opcode, length = struct.unpack_from("<BQ", data, at)
        out.append((opcode, at, data[at + 9:at + 9 + length]))
        at += 9 + length
    assert at == end
    return out


def test_each_chunks_message_indexes_point_at_every_message_of_the_chunk(tmp_path):
    import zstandard
    data = small_chunked_bag(tmp_path).mcap_path.read_bytes()
    with open(tmp_path / "bag" / "bag_0.mcap", "rb") as f:
        chunk_indexes = mcap_reader.SeekingReader(f).get_summary().chunk_indexes
    for index in chunk_indexes:
        ((opcode, _, chunk),) = records_at(data, index.chunk_start_offset, index.chunk_start_offset + index.chunk_length)
        start, end, size, crc, n = struct.unpack_from("<QQQII", chunk)
        records = zstandard.decompress(chunk[32 + n + 8:], size)   # after the compression's name and the length
        assert (opcode, chunk[32:32 + n], zlib.crc32(records)) == (0x06, b"zstd", crc)
        messages = {}    # channel -> [(log_time, offset)] of the chunk's messages
        for op, at, content in records_at(records, 0, len(records)):
            assert op == 0x05
            channel, _, log_time = struct.unpack_from("<HIQ", content)
            messages.setdefault(channel, []).append((log_time, at))
        assert (start, end) == (min(t for m in messages.values() for t, _ in m),
                                max(t for m in messages.values() for t, _ in m))
        # The message indexes follow the chunk, one per channel, their length in the chunk index.
        after = index.chunk_start_offset + index.chunk_length
        indexes = records_at(data, after, after + index.message_index_length)
        assert {channel: at for channel, at in index.message_index_offsets.items()} == {
            struct.unpack_from("<H", content)[0]: at for _, at, content in indexes}
        for op, _, content in indexes:
            channel, length = struct.unpack_from("<HI", content)
            pairs = struct.unpack_from(f"<{length // 8}Q", content, 6)
            assert op == 0x07 and list(zip(pairs[0::2], pairs[1::2])) == messages[channel]


def test_the_summary_offsets_find_each_group_of_the_summary(tmp_path):
    data = small_chunked_bag(tmp_path).mcap_path.read_bytes()
    _, _, summary_start, offsets_start, _ = struct.unpack("<BQQQI", data[-len(MAGIC) - 29:-len(MAGIC)])
    groups = {}
    for op, _, content in records_at(data, offsets_start, len(data) - len(MAGIC) - 29):
        assert op == 0x0E
        opcode, start, length = struct.unpack("<BQQ", content)
        groups[opcode] = [r[0] for r in records_at(data, start, start + length)]
    assert groups == {0x03: [0x03, 0x03], 0x04: [0x04, 0x04], 0x0B: [0x0B], 0x08: [0x08] * len(groups[0x08]),
                      0x0A: [0x0A], 0x0D: [0x0D, 0x0D]}
    # The groups are the summary, in order, from its start to the offsets.
    assert [r[0] for r in records_at(data, summary_start, offsets_start)] == sum(groups.values(), [])


def test_ids_the_default_sequence_and_an_empty_files_statistics_are_mcaps_own(tmp_path):
    """What mcap's own writer gives for the same calls: schema and channel ids from 1, sequence 0 when none is
    given, and a time window of (0, 0) in a file without messages."""
    from mcap.writer import Writer
    from arm_recording.mcap_file import McapFile
    ours, theirs = tmp_path / "ours.mcap", tmp_path / "theirs.mcap"
    with open(ours, "wb") as f:
        writer = McapFile(f, 4096)
        writer.start("ros2", "test")
        ids = [writer.register_schema(f"s{i}", "ros2msg", b"") for i in range(2)]
        ids += [writer.register_channel(f"/c{i}", "cdr", ids[i], {}) for i in range(2)]
        writer.finish()
    with open(theirs, "wb") as f:
        writer = Writer(f)
        writer.start("ros2", "test")
        expected = [writer.register_schema(f"s{i}", "ros2msg", b"") for i in range(2)]
        expected += [writer.register_channel(f"/c{i}", "cdr", expected[i], {}) for i in range(2)]
        writer.finish()
    assert ids == expected == [1, 2, 1, 2]
    for path in (ours, theirs):
        with open(path, "rb") as f:
            stats = mcap_reader.SeekingReader(f).get_summary().statistics
        assert (stats.message_start_time, stats.message_end_time, stats.message_count) == (0, 0, 0)
    with open(tmp_path / "one.mcap", "wb") as f:
        writer = McapFile(f, 4096)
        writer.start("ros2", "test")
        writer.register_channel("/a", "cdr", writer.register_schema("s", "ros2msg", b""), {})
        writer.add_message(1, log_time=5, data=b"x", publish_time=6)
        writer.finish()
    with open(tmp_path / "one.mcap", "rb") as f:
        (message,) = [m for _, _, m in mcap_reader.SeekingReader(f).iter_messages()]
    assert (message.sequence, message.log_time, message.publish_time, message.data) == (0, 5, 6, b"x")


def test_a_chunk_closes_as_soon_as_it_holds_chunk_size_bytes(tmp_path):
    from arm_recording.mcap_file import McapFile
    record = 9 + 22 + 97           # a message record: opcode and length, its fields, 97 bytes of data
    with open(tmp_path / "x.mcap", "wb") as f:
        writer = McapFile(f, 8 * record)
        writer.start("ros2", "test")
        writer.register_channel("/a", "cdr", writer.register_schema("s", "ros2msg", b""), {})
        for i in range(20):
            writer.add_message(1, log_time=i, data=bytes(97), publish_time=i)
        writer.finish()
    with open(tmp_path / "x.mcap", "rb") as f:
        chunks = mcap_reader.SeekingReader(f).get_summary().chunk_indexes
    assert [(c.message_start_time, c.message_end_time, c.uncompressed_size) for c in chunks] == [
        (0, 7, 8 * record), (8, 15, 8 * record), (16, 19, 4 * record)]
