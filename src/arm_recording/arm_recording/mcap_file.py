"""An MCAP file writer with a lean per-message path (the records of the MCAP specification, mcap.dev/spec).

The recorder writes every message of a run, six to a step of a 1 kHz loop, in the loop's own process when
the stack runs composed. mcap's Python `Writer` makes a record object and several builder calls for each
message (6.5 µs here); this writer appends a message's record to the open chunk with one `struct.pack`
(about 1 µs) and keeps its index entry in a flat list.

What it writes, in order: the magic and a Header; Schema and Channel records in the data section as they
are registered (so a killed file has every channel before its messages); zstd Chunks, each followed by
its Message Index records in the same write, so a failed write can be cut back to a record boundary;
Attachment and Metadata records between chunks; then DataEnd, the summary (schemas, channels,
statistics, chunk, attachment and metadata indexes, summary offsets) and the Footer with the summary's
CRC. `stream` needs `write(bytes)` and `tell()`.
"""
from __future__ import annotations

import struct
import zlib
from array import array

import zstandard

MAGIC = b"\x89MCAP0\r\n"

HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = range(0x01, 0x09)
ATTACHMENT, ATTACHMENT_INDEX, STATISTICS, METADATA, METADATA_INDEX, SUMMARY_OFFSET, DATA_END = range(0x09, 0x10)

_RECORD = struct.Struct("<BQ")                  # opcode, content length
_MESSAGE = struct.Struct("<BQHIQQ")             # record head, channel id, sequence, log and publish time
_MESSAGE_FIELDS = _MESSAGE.size - _RECORD.size  # 22 bytes before the message's data


def _string(text: str) -> bytes:
    raw = text.encode()
    return struct.pack("<I", len(raw)) + raw


def _string_map(mapping) -> bytes:
    body = b"".join(_string(str(k)) + _string(str(v)) for k, v in mapping.items())
    return struct.pack("<I", len(body)) + body


def _record(opcode: int, content: bytes) -> bytes:
    return _RECORD.pack(opcode, len(content)) + content


class _Chunk:
    """The open chunk: its records uncompressed, each channel's (log_time, offset) pairs, its time span."""

    def __init__(self):
        self.records = bytearray()
        self.index: dict[int, list[int]] = {}
        self.start = self.end = None

    def add(self, channel_id: int, sequence: int, log_time: int, publish_time: int, data: bytes) -> None:
        records = self.records
        offset = len(records)
        records += _MESSAGE.pack(MESSAGE, _MESSAGE_FIELDS + len(data), channel_id, sequence, log_time, publish_time)
        records += data
        entries = self.index.get(channel_id)
        if entries is None:
            entries = self.index[channel_id] = []
        entries += (log_time, offset)
        if self.start is None or log_time < self.start:
            self.start = log_time
        if self.end is None or log_time > self.end:
            self.end = log_time


class McapFile:
    """One MCAP file written to `stream`: `start`, register schemas and channels, add messages, attachments and
    metadata, `finish`. Messages go into zstd chunks of about `chunk_size` uncompressed bytes."""

    def __init__(self, stream, chunk_size: int):
        self._stream, self._chunk_size = stream, chunk_size
        self._chunk = _Chunk()
        self._schemas: list[bytes] = []
        self._channels: list[bytes] = []
        self._chunk_indexes: list[bytes] = []
        self._attachment_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._message_counts: dict[int, int] = {}
        self._message_start = self._message_end = None

    # -- the data section ------------------------------------------------------------------------------
    def start(self, profile: str, library: str) -> None:
        self._stream.write(MAGIC + _record(HEADER, _string(profile) + _string(library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema_id = len(self._schemas) + 1
        record = _record(SCHEMA, struct.pack("<H", schema_id) + _string(name) + _string(encoding)
                         + struct.pack("<I", len(data)) + data)
        self._stream.write(record)
        self._schemas.append(record)
        return schema_id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata) -> int:
        channel_id = len(self._channels) + 1
        record = _record(CHANNEL, struct.pack("<HH", channel_id, schema_id) + _string(topic)
                         + _string(message_encoding) + _string_map(metadata))
        self._stream.write(record)
        self._channels.append(record)
        return channel_id

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0) -> None:
        self._chunk.add(channel_id, sequence, log_time, publish_time, data)
        self._message_counts[channel_id] = self._message_counts.get(channel_id, 0) + 1
        if len(self._chunk.records) >= self._chunk_size:
            self.flush()

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str, data: bytes) -> None:
        self.flush()
        content = (struct.pack("<QQ", log_time, create_time) + _string(name) + _string(media_type)
                   + struct.pack("<Q", len(data)) + data)
        record = _record(ATTACHMENT, content + struct.pack("<I", zlib.crc32(content)))
        offset = self._stream.tell()
        self._stream.write(record)
        self._attachment_indexes.append(_record(ATTACHMENT_INDEX, struct.pack(
            "<QQQQQ", offset, len(record), log_time, create_time, len(data)) + _string(name) + _string(media_type)))

    def add_metadata(self, name: str, data) -> None:
        self.flush()
        record = _record(METADATA, _string(name) + _string_map(data))
        offset = self._stream.tell()
        self._stream.write(record)
        self._metadata_indexes.append(_record(METADATA_INDEX, struct.pack("<QQ", offset, len(record)) + _string(name)))

    def flush(self) -> None:
        """Write the open chunk and its message indexes (one write), if it holds a message."""
        chunk = self._chunk
        if not chunk.index:
            return
        self._chunk = _Chunk()
        raw = bytes(chunk.records)
        compressed = zstandard.compress(raw)
        head = struct.pack("<QQQI", chunk.start, chunk.end, len(raw), zlib.crc32(raw)) + _string("zstd")
        record = _record(CHUNK, head + struct.pack("<Q", len(compressed)) + compressed)
        chunk_offset = self._stream.tell()
        index_offsets, indexes, position = [], [], chunk_offset + len(record)
        for channel_id, entries in chunk.index.items():
            pairs = array("Q", entries).tobytes()
            index = _record(MESSAGE_INDEX, struct.pack("<HI", channel_id, len(pairs)) + pairs)
            index_offsets.append(struct.pack("<HQ", channel_id, position))
            indexes.append(index)
            position += len(index)
        indexes_length = position - chunk_offset - len(record)
        self._stream.write(record + b"".join(indexes))
        offsets = b"".join(index_offsets)
        self._chunk_indexes.append(_record(CHUNK_INDEX, struct.pack(
            "<QQQQI", chunk.start, chunk.end, chunk_offset, len(record), len(offsets)) + offsets
            + struct.pack("<Q", indexes_length) + _string("zstd") + struct.pack("<QQ", len(compressed), len(raw))))
        if self._message_start is None or chunk.start < self._message_start:
            self._message_start = chunk.start
        if self._message_end is None or chunk.end > self._message_end:
            self._message_end = chunk.end

    # -- the summary -----------------------------------------------------------------------------------
    def finish(self) -> None:
        """The last chunk, DataEnd, the summary and the footer. The stream stays open."""
        self.flush()
        self._stream.write(_record(DATA_END, struct.pack("<I", 0)))   # no data section CRC (mcap's default too)
        summary_start = self._stream.tell()
        counts = b"".join(struct.pack("<HQ", c, n) for c, n in self._message_counts.items())
        statistics = _record(STATISTICS, struct.pack(
            "<QHIIIIQQI", sum(self._message_counts.values()), len(self._schemas), len(self._channels),
            len(self._attachment_indexes), len(self._metadata_indexes), len(self._chunk_indexes),
            self._message_start or 0, self._message_end or 0, len(counts)) + counts)
        groups = ((SCHEMA, self._schemas), (CHANNEL, self._channels), (STATISTICS, [statistics]),
                  (CHUNK_INDEX, self._chunk_indexes), (ATTACHMENT_INDEX, self._attachment_indexes),
                  (METADATA_INDEX, self._metadata_indexes))
        summary, offsets = bytearray(), bytearray()
        for opcode, records in groups:
            if records:
                group = b"".join(records)
                offsets += _record(SUMMARY_OFFSET, struct.pack("<BQQ", opcode, summary_start + len(summary),
                                                                len(group)))
                summary += group
        offsets_start = summary_start + len(summary)
        summary += offsets
        footer_head = _RECORD.pack(FOOTER, 20) + struct.pack("<QQ", summary_start, offsets_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._stream.write(bytes(summary) + footer_head + struct.pack("<I", crc) + MAGIC)
