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


class MalformedMcap(McapError):
    pass


def records(path: Path, end: int) -> Iterator[RecordMessage | Schema | Channel | Attachment | Metadata]:
    """The messages (in and out of chunks), schemas, channels, attachments and metadata of the first `end`
    bytes of `path`, which must be whole records after the magic (`bag_reader.scan_mcap`'s readable part)."""
    with open(path, "rb") as f:
        data = f.read(end)
    yield from _records(data, memoryview(data), len(MAGIC), len(data), top_level=True)


def _records(data, view: memoryview, offset: int, end: int, top_level: bool) -> Iterator:
    head, message_head = _RECORD_HEAD.unpack_from, _MESSAGE_HEAD.unpack_from
    while offset < end:
        if offset + _RECORD_HEAD.size > end:
            raise MalformedMcap(f"a record header at offset {offset} runs past the end")
        opcode, length = head(data, offset)
        body = offset + _RECORD_HEAD.size
        stop = body + length
        if stop > end:
            raise MalformedMcap(f"a record at offset {offset} runs past the end ({length} bytes)")
        if opcode == _MESSAGE:
            if length < _MESSAGE_HEAD.size:
                raise MalformedMcap(f"a message at offset {offset} is {length} bytes long")
            yield RecordMessage(*message_head(data, body), bytes(view[body + _MESSAGE_HEAD.size:stop]))
        elif opcode in _READERS:
            yield _READERS[opcode](ReadDataStream(BytesIO(view[body:stop])))
        elif opcode == _CHUNK and top_level:
            chunk = _decompressed(data, view, body, stop)
            yield from _records(chunk, memoryview(chunk), 0, len(chunk), top_level=False)
        elif opcode == _DATA_END and top_level:
            (expected,) = struct.unpack_from("<I", data, body)
            if expected != 0 and zlib.crc32(view[:offset]) != expected:
                raise MalformedMcap(f"the data section's CRC does not match (expected {expected})")
        elif opcode == _FOOTER and top_level:
            return
        offset = stop


def _decompressed(data, view: memoryview, body: int, stop: int) -> bytes:
    """A chunk's records, its CRC checked where it has one."""
    _, _, size, crc, name_length = _CHUNK_HEAD.unpack_from(data, body)
    at = body + _CHUNK_HEAD.size
    compression = bytes(view[at:at + name_length]).decode()
    (records_length,) = struct.unpack_from("<Q", data, at + name_length)
    start = at + name_length + 8
    if start + records_length > stop:
        raise MalformedMcap(f"a chunk at offset {body - _RECORD_HEAD.size} holds more than its record")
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
