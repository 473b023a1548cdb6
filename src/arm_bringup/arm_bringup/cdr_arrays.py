"""JointState and one-point JointTrajectory time series straight from raw CDR, without per-message objects.

A 20 s run holds ~40 000 of these messages; decoding each into Python objects takes seconds. Their layout
repeats (same joint names, same array lengths), so the first message gives the byte offsets of every field
and the whole series is read as one numpy array. Messages whose layout differs are parsed one by one.

CDR (XCDR1, little endian): a 4-byte encapsulation header, then fields aligned to their size relative to
the end of that header; strings are uint32 length (with the NUL) + bytes; sequences are uint32 count +
elements.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

_ORIGIN = 4   # alignment is relative to the end of the encapsulation header


class _Cursor:
    def __init__(self, data: bytes):
        if data[:2] not in (b"\x00\x01", b"\x00\x03"):
            raise ValueError("not little-endian CDR")
        self.data, self.pos = data, _ORIGIN

    def align(self, n: int) -> None:
        self.pos += (-(self.pos - _ORIGIN)) % n

    def u32(self) -> int:
        self.align(4)
        (v,) = struct.unpack_from("<I", self.data, self.pos)
        self.pos += 4
        return v

    def i32(self) -> int:
        self.align(4)
        (v,) = struct.unpack_from("<i", self.data, self.pos)
        self.pos += 4
        return v

    def string(self) -> str:
        n = self.u32()
        s = self.data[self.pos:self.pos + n - 1].decode()
        self.pos += n
        return s

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.u32())]

    def doubles(self) -> tuple[int, int]:
        """(offset, count) of a double sequence; the cursor moves past it."""
        n = self.u32()
        if n:
            self.align(8)
        offset = self.pos
        self.pos += 8 * n
        return offset, n


@dataclass
class Layout:
    names: list[str]
    arrays: list[tuple[int, int]]   # (offset, count) per double sequence, in field order
    length: int
    stamp_offset: int = _ORIGIN


def joint_state_layout(data: bytes) -> Layout:
    c = _Cursor(data)
    c.i32(), c.u32(), c.string()
    names = c.strings()
    arrays = [c.doubles() for _ in range(3)]
    return Layout(names, arrays, len(data))


def trajectory_layout(data: bytes) -> Layout:
    """A JointTrajectory with exactly one point: positions, velocities, accelerations, effort."""
    c = _Cursor(data)
    c.i32(), c.u32(), c.string()
    names = c.strings()
    if c.u32() != 1:
        raise ValueError("expected a one-point JointTrajectory")
    arrays = [c.doubles() for _ in range(4)]
    return Layout(names, arrays, len(data))


def first_of_each_stamp(stamps: np.ndarray) -> np.ndarray:
    """Rows of the first message of each stamp, in stamp order (a re-sent message is a copy)."""
    return np.unique(stamps, return_index=True)[1]


def series(raws: list[bytes], layout_of) -> tuple[np.ndarray, list[str], list[np.ndarray]]:
    """(stamps_ns, names, [one (n, count) array per double sequence]) of messages with a shared layout.

    Messages whose layout differs from the first are parsed on their own; a name order that differs is an
    error (the stack never changes it within a topic).
    """
    if not raws:
        return np.zeros(0, dtype=np.int64), [], []
    first = layout_of(raws[0])
    same = [len(r) == first.length for r in raws]
    out = [np.full((len(raws), n), np.nan) for _, n in first.arrays]
    stamps = np.empty(len(raws), dtype=np.int64)
    idx = np.flatnonzero(same)
    if len(idx):
        block = np.frombuffer(b"".join(raws[i] for i in idx), dtype=np.uint8).reshape(len(idx), first.length)
        # Same length is not same layout: every byte but the stamp and the array payloads must match.
        structural = np.ones(first.length, dtype=bool)
        structural[first.stamp_offset:first.stamp_offset + 8] = False
        for offset, n in first.arrays:
            structural[offset:offset + 8 * n] = False
        alike = np.all(block[:, structural] == block[0, structural], axis=1)
        for i in idx[~alike]:
            same[i] = False
        idx, block = idx[alike], block[alike]
        sec = block[:, first.stamp_offset:first.stamp_offset + 4].copy().view("<i4")[:, 0].astype(np.int64)
        nsec = block[:, first.stamp_offset + 4:first.stamp_offset + 8].copy().view("<u4")[:, 0].astype(np.int64)
        stamps[idx] = sec * 1_000_000_000 + nsec
        for k, (offset, n) in enumerate(first.arrays):
            if n:
                out[k][idx] = block[:, offset:offset + 8 * n].copy().view("<f8")
    for i in np.flatnonzero(~np.asarray(same)):
        lay = layout_of(raws[i])
        if lay.names != first.names:
            raise ValueError(f"message {i} changes the joint names: {lay.names} vs {first.names}")
        sec, nsec = struct.unpack_from("<iI", raws[i], lay.stamp_offset)
        stamps[i] = sec * 1_000_000_000 + nsec
        for k, (offset, n) in enumerate(lay.arrays):
            if n:
                out[k][i] = np.frombuffer(raws[i], dtype="<f8", count=n, offset=offset)
    return stamps, first.names, out
