"""The records of an MCAP file's readable part, with one struct call a message.

mcap's StreamReader parses every field of every record through a Python call of its own: a 20 s flex2 run
holds 120 000 messages and their indexes, which made that most of `arm analyze`'s time. Here a chunk is
decompressed and its messages cut out of it directly, index records are skipped unread, and the rarer records
(schemas, channels, attachments, metadata) go through mcap's own record readers. The chunks' and the data
section's CRCs are checked as mcap's reader checks them with `validate_crcs`.
"""
from __future__ import annotations

import struct
import zlib
from io import BytesIO
from pathlib import Path
from typing import Iterator, NamedTuple

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError, UnsupportedCompressionError
from mcap.records import Attachment, Channel, Metadata, Schema

MAGIC = b"\x89MCAP0\r\n"
_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _ATTACHMENT, _METADATA, _DATA_END, _FOOTER = \
    0x03, 0x04, 0x05, 0x06, 0x09, 0x0C, 0x0F, 0x02
_READERS = {_SCHEMA: Schema.read, _CHANNEL: Channel.read, _ATTACHMENT: Attachment.read, _METADATA: Metadata.read}
_RECORD_HEAD = struct.Struct("<BQ")          # opcode, content length
_MESSAGE_HEAD = struct.Struct("<HIQQ")       # channel id, sequence, log time, publish time
_CHUNK_HEAD = struct.Struct("<QQQII")        # start, end, uncompressed size, uncompressed CRC, compression length


class RecordMessage(NamedTuple):
    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes


class ChunkSpan(NamedTuple):
    """Yielded before a chunk's records when asked (`records(..., spans=True)`): its log-time range [ns]."""

    start_time: int
    end_time: int


class MalformedMcap(McapError):
    pass


def records(path: Path, end: int, spans: bool = False, log_range: tuple[int, int] | None = None) -> Iterator:
    """The messages (in and out of chunks), schemas, channels, attachments and metadata of the first `end`
    bytes of `path`, which must be whole records after the magic (`bag_reader.scan_mcap`'s readable part).

    One top-level record is in memory at a time (a chunk and its decompressed records), so the memory is that
    of the largest chunk, whatever the file's length. `spans`: a `ChunkSpan` before each chunk's records.
    `log_range` (first, last) [ns]: a chunk whose messages all lie outside it is skipped undecompressed (the
    messages of the chunks read are all yielded; the caller keeps the ones it wants).
    """
    with open(path, "rb") as f:
        magic = f.read(len(MAGIC))
        yield from _top_level(f, len(magic), end, spans, log_range, zlib.crc32(magic))


def _top_level(f, offset: int, end: int, spans: bool, log_range, crc: int) -> Iterator:
    """The records from `offset` to `end`, read one by one; `crc` is the data section's CRC so far."""
    while offset < end:
        head = f.read(_RECORD_HEAD.size)
        if offset + _RECORD_HEAD.size > end or len(head) < _RECORD_HEAD.size:
            raise MalformedMcap(f"a record header at offset {offset} runs past the end")
        opcode, length = _RECORD_HEAD.unpack(head)
        if offset + _RECORD_HEAD.size + length > end:
            raise MalformedMcap(f"a record at offset {offset} runs past the end ({length} bytes)")
        if opcode == _DATA_END:
            body = f.read(length)
            (expected,) = struct.unpack_from("<I", body, 0)
            if expected != 0 and crc != expected:
                raise MalformedMcap(f"the data section's CRC does not match (expected {expected})")
        elif opcode == _FOOTER:
            return
        else:
            body = f.read(length)
            crc = zlib.crc32(body, zlib.crc32(head, crc))
            yield from _one_record(opcode, body, offset, spans, log_range)
        offset += _RECORD_HEAD.size + length


def _one_record(opcode: int, body: bytes, offset: int, spans: bool, log_range) -> Iterator:
    """The records of the top-level record at `offset`: a chunk's (unless outside `log_range`), or itself."""
    if opcode == _CHUNK:
        start, stop = struct.unpack_from("<QQ", body, 0)
        if log_range is not None and (stop < log_range[0] or start > log_range[1]):
            return
        if spans:
            yield ChunkSpan(start, stop)
        chunk = _decompressed(body, memoryview(body), offset)
        yield from _chunk_records(chunk, memoryview(chunk))
    elif opcode == _MESSAGE or opcode in _READERS:
        yield _record(opcode, body, memoryview(body), 0, len(body), offset)


def _chunk_records(data: bytes, view: memoryview) -> Iterator:
    """The records of a chunk's decompressed data."""
    offset, end, head, message_head = 0, len(data), _RECORD_HEAD.unpack_from, _MESSAGE_HEAD.unpack_from
    while offset < end:
        if offset + _RECORD_HEAD.size > end:
            raise MalformedMcap(f"a record header at offset {offset} runs past the end")
        opcode, length = head(data, offset)
        body = offset + _RECORD_HEAD.size
        stop = body + length
        if stop > end:
            raise MalformedMcap(f"a record at offset {offset} runs past the end ({length} bytes)")
        if opcode == _MESSAGE:   # the common case, cut out here: a function call a message costs
            if length < _MESSAGE_HEAD.size:
                raise MalformedMcap(f"a message at offset {offset} is {length} bytes long")
            yield RecordMessage(*message_head(data, body), bytes(view[body + _MESSAGE_HEAD.size:stop]))
        elif opcode in _READERS:
            yield _record(opcode, data, view, body, stop, offset)
        offset = stop


def _record(opcode: int, data, view: memoryview, body: int, stop: int, offset: int):
    """The message, schema, channel, attachment or metadata record at `offset`, whose body is data[body:stop]."""
    if opcode == _MESSAGE:
        if stop - body < _MESSAGE_HEAD.size:
            raise MalformedMcap(f"a message at offset {offset} is {stop - body} bytes long")
        return RecordMessage(*_MESSAGE_HEAD.unpack_from(data, body), bytes(view[body + _MESSAGE_HEAD.size:stop]))
    return _READERS[opcode](ReadDataStream(BytesIO(view[body:stop])))


def _decompressed(body: bytes, view: memoryview, offset: int) -> bytes:
    """The records of the chunk at `offset` whose body is `body`, its CRC checked where it has one."""
    _, _, size, crc, name_length = _CHUNK_HEAD.unpack_from(body, 0)
    at = _CHUNK_HEAD.size
    compression = bytes(view[at:at + name_length]).decode()
    (records_length,) = struct.unpack_from("<Q", body, at + name_length)
    start = at + name_length + 8
    if start + records_length > len(body):
        raise MalformedMcap(f"a chunk at offset {offset} holds more than its record")
    compressed = view[start:start + records_length]
    if compression == "zstd":
        import zstandard
        chunk = zstandard.decompress(compressed, size)
    elif compression == "lz4":
        try:
            import lz4.frame
        except ImportError as err:
            raise UnsupportedCompressionError("lz4") from err
        chunk = lz4.frame.decompress(compressed)
    elif compression == "":
        chunk = bytes(compressed)
    else:
        raise UnsupportedCompressionError(compression)
    if crc != 0 and zlib.crc32(chunk) != crc:
        raise MalformedMcap(f"a chunk's CRC does not match (expected {crc}, computed {zlib.crc32(chunk)})")
    return chunk
