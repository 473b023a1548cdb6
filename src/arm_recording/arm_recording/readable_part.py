"""The readable part of an MCAP file: where it ends, and why, and its records.

A recording that was killed has no summary or footer and may end in the middle of a record; one whose disk
filled up ends at a record boundary; a crash can leave a zero-filled tail. `scan_mcap` walks the top-level
records by their headers alone (an opcode byte and a u64 length, mcap.dev/spec) to the last complete one, and
`readable_records` reads exactly that prefix (`arm_recording.mcap_records`, CRCs checked). A file that does not
start with MCAP's magic is no MCAP at all (McapError), unless it is a prefix of the magic (killed before its
first bytes were out).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, Callable, Iterator

from mcap.exceptions import McapError

from arm_recording import mcap_records

MAGIC = b"\x89MCAP0\r\n"
_RECORD_HEAD = 9     # opcode (u8) and content length (u64)
_OP_FOOTER = 0x02
_OP_NAMES = {0x01: "Header", 0x02: "Footer", 0x03: "Schema", 0x04: "Channel", 0x05: "Message",
             0x06: "Chunk", 0x07: "MessageIndex", 0x08: "ChunkIndex", 0x09: "Attachment",
             0x0A: "AttachmentIndex", 0x0B: "Statistics", 0x0C: "Metadata",
             0x0D: "MetadataIndex", 0x0E: "SummaryOffset", 0x0F: "DataEnd"}


@dataclass
class Scan:
    """Where the readable part of one MCAP file ends, and why."""

    readable_end: int
    complete: bool
    reason: str = ""


def scan_mcap(stream: BinaryIO, size: int) -> Scan:
    """Walk the top-level records of an MCAP file without reading their bodies."""
    stream.seek(0)
    magic = stream.read(len(MAGIC))
    if magic != MAGIC:
        if MAGIC.startswith(magic):  # killed before the writer got its first bytes out
            return Scan(0, False, f"file ends inside the opening magic ({len(magic)} bytes)")
        raise McapError("not an MCAP file (bad magic)")
    offset = len(MAGIC)
    while True:
        head = stream.read(_RECORD_HEAD)
        if len(head) == 0:
            return Scan(offset, False, f"no footer or summary: file ends after {offset} bytes, "
                                        "at a record boundary (recording stopped uncleanly)")
        if len(head) < _RECORD_HEAD:
            return Scan(offset, False, f"file ends inside a record header at offset {offset}")
        opcode, length = struct.unpack("<BQ", head)
        name = _OP_NAMES.get(opcode)
        if name is None and opcode < 0x80:
            # 0x00 and unassigned opcodes: zero-filled or garbage tail (e.g. after a crash).
            return Scan(offset, False, f"invalid record opcode 0x{opcode:02x} at offset {offset}")
        end = offset + _RECORD_HEAD + length
        if end > size:
            return Scan(offset, False, f"file ends inside a {name or 'record'} record at offset "
                                        f"{offset} ({size - offset - _RECORD_HEAD} of {length} bytes present)")
        if opcode == _OP_FOOTER:
            stream.seek(end)
            if stream.read(len(MAGIC)) != MAGIC:
                return Scan(end, False, "footer is not followed by the closing magic")
            return Scan(end + len(MAGIC), True)
        stream.seek(end)
        offset = end


class Bounded:
    """Read-only view of the first ``limit`` bytes of a file."""

    def __init__(self, stream: BinaryIO, limit: int):
        self._stream = stream
        self._left = limit

    def read(self, n: int = -1) -> bytes:
        if n < 0 or n > self._left:
            n = self._left
        data = self._stream.read(n)
        self._left -= len(data)
        return data


def readable_records(path: Path, spans: bool = False,
                     log_range: tuple[int, int] | None = None) -> tuple[Iterator[Any], Scan, Callable[[], str]]:
    """(the records of the readable part of ``path``, where that part ends and why, a callable that says why the
    records stopped early: a chunk found corrupt while reading, "" when none was). `spans` and `log_range` are
    `mcap_records.records`'."""
    with open(path, "rb") as stream:
        scan = scan_mcap(stream, path.stat().st_size)
    late_error = [""]

    def generate() -> Iterator[Any]:
        if scan.readable_end == 0:
            return
        try:
            yield from mcap_records.records(path, scan.readable_end, spans, log_range)
        except Exception as err:  # corrupt chunk (bad zstd data, CRC mismatch, ...)
            late_error[0] = f"unreadable record: {type(err).__name__}: {err}"

    return generate(), scan, lambda: late_error[0]
