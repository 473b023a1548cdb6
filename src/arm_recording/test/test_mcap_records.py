"""Our MCAP record reader (arm_recording.mcap_records) against mcap's StreamReader, the reader it replaces:
the same records from our writer's files and from mcap's own writer (zstd, lz4, uncompressed chunks, messages
outside chunks), and every CRC mcap's reader checks."""
import struct
import zlib

import pytest

from arm_recording.mcap_records import MalformedMcap, RecordMessage, records
from known_bags import small_chunked_bag

mcap_records = pytest.importorskip("mcap.records")
stream_reader = pytest.importorskip("mcap.stream_reader")
mcap_writer = pytest.importorskip("mcap.writer")


def theirs(path):
    """mcap's records, in our reader's form: messages as RecordMessage, the records we keep as they are."""
    kept = (mcap_records.Schema, mcap_records.Channel, mcap_records.Attachment, mcap_records.Metadata)
    out = []
    with open(path, "rb") as f:
        for r in stream_reader.StreamReader(f, validate_crcs=True).records:
            if isinstance(r, mcap_records.Message):
                out.append(RecordMessage(r.channel_id, r.sequence, r.log_time, r.publish_time, bytes(r.data)))
            elif isinstance(r, kept):
                out.append(r)
    return out


def ours(path):
    return list(records(path, path.stat().st_size))


def mcap_written(path, compression, chunked=True):
    """A file from mcap's writer: a schema, two channels, 300 messages, an attachment and a metadata record."""
    with open(path, "wb") as f:
        w = mcap_writer.Writer(f, chunk_size=1500 if chunked else 0, compression=compression,
                               use_chunking=chunked)
        w.start()
        schema = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        channels = [w.register_channel(topic, "cdr", schema, {"k": topic}) for topic in ("/a", "/b")]
        for i in range(300):
            w.add_message(channels[i % 2], log_time=10 * i, data=bytes([i % 251]) * (i % 40), publish_time=10 * i + 1,
                          sequence=i)
        w.add_attachment(5, 6, "notes.txt", "text/plain", b"hello")
        w.add_metadata("run", {"a": "b"})
        w.finish()
    return path


def test_our_writers_files_read_as_mcaps_reader_reads_them(tmp_path):
    path = small_chunked_bag(tmp_path).mcap_path
    got = ours(path)
    assert got == theirs(path)
    assert sum(type(r) is RecordMessage for r in got) == 799


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
@pytest.mark.parametrize("chunked", [True, False])
def test_mcaps_writers_files_read_as_mcaps_reader_reads_them(tmp_path, compression, chunked):
    kind = getattr(mcap_writer.CompressionType, compression.upper())
    path = mcap_written(tmp_path / "x.mcap", kind, chunked)
    got = ours(path)
    assert got == theirs(path)
    assert [r.sequence for r in got if type(r) is RecordMessage] == list(range(300))


def test_a_damaged_chunk_is_an_error_not_wrong_messages(tmp_path):
    path = mcap_written(tmp_path / "x.mcap", mcap_writer.CompressionType.NONE)
    data = bytearray(path.read_bytes())
    at = data.index(bytes([7]) * 7)          # inside an uncompressed chunk: only its CRC can tell
    data[at] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(MalformedMcap, match="chunk's CRC"):
        ours(path)


def test_the_data_section_crc_is_checked_where_the_writer_gave_one(tmp_path):
    """Both our writer and mcap's write 0 (none); a writer that gives one has it checked, as mcap's reader does."""
    path = mcap_written(tmp_path / "x.mcap", mcap_writer.CompressionType.ZSTD)
    data = bytearray(path.read_bytes())
    crc_at = data.rindex(b"\x0f\x04\x00\x00\x00\x00\x00\x00\x00") + 9     # DataEnd: opcode, length 4, its CRC
    right = zlib.crc32(bytes(data[:crc_at - 9]))
    for crc, readable in ((right, True), (right ^ 1, False)):
        struct.pack_into("<I", data, crc_at, crc)
        path.write_bytes(bytes(data))
        if readable:
            assert ours(path) == theirs(path)
        else:
            with pytest.raises(MalformedMcap, match="data section's CRC"):
                ours(path)


def test_a_record_longer_than_the_readable_part_is_an_error(tmp_path):
    path = mcap_written(tmp_path / "x.mcap", mcap_writer.CompressionType.ZSTD)
    with pytest.raises(MalformedMcap, match="runs past the end"):
        list(records(path, 40))    # the magic, the header, then a cut


MAGIC = b"\x89MCAP0\r\n"


def record(opcode, content=b""):
    return struct.pack("<BQ", opcode, len(content)) + content


def message(channel, sequence, log_time, data):
    return record(0x05, struct.pack("<HIQQ", channel, sequence, log_time, log_time + 1) + data)


def chunk(records, crc=None, compression=b"", length=None):
    """A Chunk record by the specification: time span, size, CRC, compression, then the records."""
    body = struct.pack("<QQQI", 0, 9, len(records), zlib.crc32(records) if crc is None else crc)
    body += struct.pack("<I", len(compression)) + compression
    return record(0x06, body + struct.pack("<Q", len(records) if length is None else length) + records)


def read(tmp_path, data, end=None):
    path = tmp_path / "x.mcap"
    path.write_bytes(data)
    return list(records(path, len(data) if end is None else end))


def test_records_a_reader_does_not_know_are_skipped_even_empty_ones_at_the_end(tmp_path):
    data = MAGIC + message(1, 7, 10, b"a") + record(0x80, b"custom") + record(0x81)
    assert read(tmp_path, data) == [RecordMessage(1, 7, 10, 11, b"a")]


def test_inside_a_chunk_only_its_messages_count_a_footer_there_ends_nothing(tmp_path):
    inner = message(1, 0, 1, b"x") + record(0x02, bytes(20)) + record(0x0F, bytes(4)) + message(1, 1, 2, b"y")
    got = read(tmp_path, MAGIC + chunk(inner) + message(2, 2, 3, b"z"))
    assert [(m.channel_id, m.data) for m in got] == [(1, b"x"), (1, b"y"), (2, b"z")]


def test_a_chunk_without_a_crc_is_read_unchecked(tmp_path):
    assert read(tmp_path, MAGIC + chunk(message(1, 0, 5, b"q"), crc=0)) == [RecordMessage(1, 0, 5, 6, b"q")]
    with pytest.raises(MalformedMcap, match=r"^a chunk's CRC does not match \(expected 1, computed \d+\)$"):
        read(tmp_path, MAGIC + chunk(message(1, 0, 5, b"q"), crc=1))


def test_what_does_not_fit_is_named_with_its_offset(tmp_path):
    data = MAGIC + message(1, 0, 5, b"abc")
    with pytest.raises(MalformedMcap, match="^a record header at offset 8 runs past the end$"):
        read(tmp_path, data, end=8 + 5)
    with pytest.raises(MalformedMcap, match=r"^a record at offset 8 runs past the end \(25 bytes\)$"):   # 22 + 3
        read(tmp_path, data, end=len(data) - 1)
    with pytest.raises(MalformedMcap, match="^a message at offset 8 is 3 bytes long$"):
        read(tmp_path, MAGIC + record(0x05, b"abc"))
    with pytest.raises(MalformedMcap, match="^a chunk at offset 8 holds more than its record$"):
        read(tmp_path, MAGIC + chunk(message(1, 0, 5, b"q"), length=200))


def test_a_wrong_data_section_crc_is_said_with_the_one_expected(tmp_path):
    with pytest.raises(MalformedMcap, match=r"^the data section's CRC does not match \(expected 5\)$"):
        read(tmp_path, MAGIC + message(1, 0, 5, b"q") + record(0x0F, struct.pack("<I", 5)))


def test_a_compression_it_cannot_read_is_named(tmp_path, monkeypatch):
    from mcap.exceptions import UnsupportedCompressionError
    with pytest.raises(UnsupportedCompressionError) as err:
        read(tmp_path, MAGIC + chunk(message(1, 0, 5, b"q"), compression=b"brotli"))
    assert "brotli" in str(err.value)
    monkeypatch.setitem(__import__("sys").modules, "lz4.frame", None)    # lz4 not installed
    with pytest.raises(UnsupportedCompressionError) as err:
        read(tmp_path, MAGIC + chunk(message(1, 0, 5, b"q"), compression=b"lz4"))
    assert "lz4" in str(err.value)
