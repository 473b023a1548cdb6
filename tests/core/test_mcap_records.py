"""Our MCAP record reader (arm_recording.mcap_records) against mcap's StreamReader, the reader it replaces:
the same records from our writer's files and from mcap's own writer (zstd, lz4, uncompressed chunks, messages
outside chunks), and every CRC mcap's reader checks."""
import struct
import zlib

import pytest

from arm_recording.mcap_records import MalformedMcap, RecordMessage, records
from test_mcap_file import small_chunked_bag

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
