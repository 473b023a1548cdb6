"""CDR of the stack's per-step messages, written and read without rosidl message objects.

Every step crosses five to seven messages between processes. Building a `sensor_msgs/JointState` in Python
and converting it to C costs tens of µs (each array element is range-checked in Python), and so does the
way back. Their layout repeats from step to step (the same names, the same array lengths), so a message is
a cached template with the stamp and the doubles written in, and a received one is read by the byte
offsets of its layout. Nodes publish the bytes (`Publisher.publish(bytes)`) and subscribe with `raw=True`;
any ROS 2 tool reads them as the standard messages they are.

CDR here is XCDR1, little endian: a 4-byte encapsulation header, then each field aligned to its size
counted from the end of that header; a string is a uint32 length (with the NUL) and its bytes; a
sequence is a uint32 count and its elements. Exact sizes: no padding after the last field (what Fast DDS
puts on the wire, and what rosbags checks).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from functools import lru_cache
from operator import itemgetter
from typing import NamedTuple

import numpy as np

ENCAPSULATION = b"\x00\x01\x00\x00"   # CDR_LE, no options
ORIGIN = 4                            # alignment counts from the end of the encapsulation header
STAMP = struct.Struct("<iI")          # builtin_interfaces/Time at offset 4 of every stamped message
_NS = 1_000_000_000
_F8 = np.dtype("<f8")


def stamp_of(data: bytes) -> int:
    """The stamp [ns] of a Clock, or of any message that starts with a std_msgs/Header."""
    try:
        sec, nsec = STAMP.unpack_from(data, ORIGIN)
    except struct.error as err:
        raise ValueError(f"malformed CDR ({len(data)} bytes): no stamp") from err
    return sec * _NS + nsec


class Cursor:
    """Reads CDR field by field (the slow path: a layout not seen before)."""

    def __init__(self, data: bytes):
        # Plain CDR_LE only: PL_CDR_LE (00 03) is a parameter list, another body the field reads would misread.
        if data[:2] != ENCAPSULATION[:2]:
            raise ValueError(f"not little-endian CDR (encapsulation {data[:2].hex(' ') or 'missing'}, "
                             "expected 00 01)")
        self.data, self.pos = data, ORIGIN

    def align(self, n: int) -> None:
        self.pos += (-(self.pos - ORIGIN)) % n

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

    def strings(self) -> tuple[str, ...]:
        return tuple(self.string() for _ in range(self.u32()))

    def doubles(self) -> tuple[int, int]:
        """(offset, count) of a double sequence; the cursor moves past it."""
        n = self.u32()
        if n:
            self.align(8)
        offset = self.pos
        self.pos += 8 * n
        return offset, n


class _Builder:
    """Writes CDR field by field into a template (once per layout)."""

    def __init__(self):
        self.buf = bytearray(ENCAPSULATION)

    def align(self, n: int) -> None:
        self.buf += bytes((-(len(self.buf) - ORIGIN)) % n)

    def u32(self, v: int) -> None:
        self.align(4)
        self.buf += struct.pack("<I", v)

    def string(self, s: str) -> None:
        raw = s.encode()
        self.u32(len(raw) + 1)
        self.buf += raw + b"\x00"

    def strings(self, items) -> None:
        self.u32(len(items))
        for s in items:
            self.string(s)

    def doubles(self, n: int) -> tuple[int, int]:
        """Room for n doubles (zeros); their (offset, count)."""
        self.u32(n)
        if n:
            self.align(8)
        offset = len(self.buf)
        self.buf += bytes(8 * n)
        return offset, n

    def header(self) -> None:
        self.buf += bytes(8)    # stamp, written per message
        self.string("")         # frame_id


@dataclass(frozen=True)
class Layout:
    """Where a message's names and double arrays sit; everything else is structure that repeats."""
    names: tuple[str, ...]
    arrays: tuple[tuple[int, int], ...]   # (offset, count) per double sequence, in field order
    length: int
    stamp_offset: int = ORIGIN

    def structure(self) -> tuple[tuple[int, int], ...]:
        """Byte ranges that are neither the stamp nor array payload: equal in every message of this layout."""
        cuts = sorted([(self.stamp_offset, self.stamp_offset + 8)] + [(o, o + 8 * n) for o, n in self.arrays])
        ranges, start = [], 0
        for a, b in cuts:
            if a > start:
                ranges.append((start, a))
            start = max(start, b)
        if start < self.length:
            ranges.append((start, self.length))
        return tuple(ranges)


def joint_state_layout(data: bytes) -> Layout:
    c = Cursor(data)
    c.i32(), c.u32(), c.string()
    names = c.strings()
    arrays = tuple(c.doubles() for _ in range(3))
    return Layout(names, arrays, len(data))


def trajectory_layout(data: bytes) -> Layout:
    """A JointTrajectory with exactly one point: positions, velocities, accelerations, effort."""
    c = Cursor(data)
    c.i32(), c.u32(), c.string()
    names = c.strings()
    if c.u32() != 1:
        raise ValueError("expected a one-point JointTrajectory")
    arrays = tuple(c.doubles() for _ in range(4))
    return Layout(names, arrays, len(data))


# -- writing ----------------------------------------------------------------------------------------------
class _Template:
    """A layout's bytes cut around its stamp and its double arrays: a message is the pieces joined with the
    stamp and the arrays' bytes (one `bytes.join`, no buffer filled in place)."""

    def __init__(self, template: bytes, arrays: tuple[tuple[int, int], ...]):
        pieces, start = [], 0
        for offset, size in [(ORIGIN, 8)] + [(o, 8 * n) for o, n in arrays]:
            pieces.append(template[start:offset])
            start = offset + size
        self.pieces = (*pieces, template[start:])

    def join(self, t_ns: int, *payloads: bytes) -> bytes:
        """The message stamped `t_ns`, with each array's little-endian doubles in field order."""
        parts = [self.pieces[0], STAMP.pack(*divmod(int(t_ns), _NS))]
        for piece, payload in zip(self.pieces[1:], payloads):
            parts += (piece, payload)
        parts.append(self.pieces[-1])
        return b"".join(parts)


@lru_cache(maxsize=64)
def _joint_state_template(names: tuple[str, ...], counts: tuple[int, int, int]) -> _Template:
    b = _Builder()
    b.header()
    b.strings(names)
    arrays = tuple(b.doubles(n) for n in counts)
    return _Template(bytes(b.buf), arrays)


@lru_cache(maxsize=64)
def _trajectory_template(names: tuple[str, ...], counts: tuple[int, int, int, int]) -> _Template:
    b = _Builder()
    b.header()
    b.strings(names)
    b.u32(1)                                  # one point
    arrays = tuple(b.doubles(n) for n in counts)
    b.align(4)
    b.buf += bytes(8)                         # time_from_start = 0
    return _Template(bytes(b.buf), arrays)


class JointStateWriter:
    """One JointState layout written from a single array holding its position, velocity and effort back to
    back (the per-step law gathers that array in one step rather than joining three of parts)."""

    def __init__(self, names, counts: tuple[int, int, int]):
        self._template = _joint_state_template(tuple(names), tuple(counts))
        self._velocity, self._effort = 8 * counts[0], 8 * (counts[0] + counts[1])
        self.size = sum(counts)

    def __call__(self, t_ns: int, flat: np.ndarray) -> bytes:
        raw = np.asarray(flat, _F8).tobytes()
        if len(raw) != 8 * self.size:
            raise ValueError(f"expected {self.size} values, got {len(raw) // 8}")
        v, e = self._velocity, self._effort
        return self._template.join(t_ns, raw[:v], raw[v:e], raw[e:])


def encode_joint_state(t_ns: int, names, position=(), velocity=(), effort=()) -> bytes:
    # tobytes() gives any array's doubles in C order, a strided view's (x[0::2]) included.
    p, v, e = np.asarray(position, _F8), np.asarray(velocity, _F8), np.asarray(effort, _F8)
    return _joint_state_template(tuple(names), (p.size, v.size, e.size)).join(t_ns, p.tobytes(), v.tobytes(),
                                                                           e.tobytes())


def encode_trajectory(t_ns: int, names, positions=(), velocities=(), accelerations=(), effort=()) -> bytes:
    p, v, a, e = (np.asarray(positions, _F8), np.asarray(velocities, _F8), np.asarray(accelerations, _F8),
                  np.asarray(effort, _F8))
    return _trajectory_template(tuple(names), (p.size, v.size, a.size, e.size)).join(
        t_ns, p.tobytes(), v.tobytes(), a.tobytes(), e.tobytes())


def encode_clock(t_ns: int) -> bytes:
    return ENCAPSULATION + STAMP.pack(*divmod(int(t_ns), _NS))


# -- reading ----------------------------------------------------------------------------------------------
def checked_layout(layout_of, data: bytes) -> Layout:
    """`layout_of(data)`, with every way bytes can fail to be that message one error: ValueError."""
    try:
        layout = layout_of(data)
    except (struct.error, UnicodeDecodeError, IndexError) as err:
        raise ValueError(f"malformed CDR ({len(data)} bytes): {err}") from err
    if any(o + 8 * n > len(data) for o, n in layout.arrays):
        raise ValueError(f"malformed CDR ({len(data)} bytes): an array runs past the end")
    return layout


class LayoutCache:
    """The layouts of one topic's messages, found once and then recognised by their structure bytes."""

    LIMIT = 16

    def __init__(self, layout_of):
        self._layout_of = layout_of
        self._known: dict[int, list[tuple[Layout, tuple, tuple]]] = {}

    def layout(self, data: bytes) -> Layout:
        for layout, structure_of, parts in self._known.get(len(data), ()):
            if structure_of(data) == parts:
                return layout
        layout = checked_layout(self._layout_of, data)
        # One C call slices out every structure range (a message is read at every step of every reader).
        structure_of = itemgetter(*(slice(a, b) for a, b in layout.structure()))
        entries = self._known.setdefault(len(data), [])
        if len(entries) < self.LIMIT:
            entries.append((layout, structure_of, structure_of(data)))
        return layout


class JointStateData(NamedTuple):
    """A received JointState: the fields the stack reads (arrays are read-only views of the bytes).

    A named tuple rather than a frozen dataclass: it is made for every message a node reads, and a frozen
    dataclass sets each field through `object.__setattr__`."""
    stamp_ns: int
    name: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class TrajectoryData(NamedTuple):
    """A received one-point JointTrajectory."""
    stamp_ns: int
    joint_names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    effort: np.ndarray


class Reader:
    """Decodes one topic's messages into `data_type` (stamp, names, then one array per double sequence).

    In a container the readers of a topic are handed the very bytes object its publisher sent: the last
    message decoded into each type is kept, and another reader of the same object takes it (bytes cannot
    change, and the decoded value cannot either)."""

    _last: dict = {}   # (layout_of, data_type) -> (bytes, decoded), shared by every reader in the process

    def __init__(self, layout_of, data_type):
        self._cache, self._type, self._key = LayoutCache(layout_of), data_type, (layout_of, data_type)

    def __call__(self, data: bytes):
        last = self._last.get(self._key)
        if last is not None and last[0] is data:
            return last[1]
        layout = self._cache.layout(data)
        # Positional arguments: numpy parses frombuffer's keywords at twice the cost of the call itself.
        value = self._type(stamp_of(data), layout.names, *[np.frombuffer(data, _F8, n, o) for o, n in layout.arrays])
        self._last[self._key] = (data, value)
        return value


def joint_state_reader() -> Reader:
    return Reader(joint_state_layout, JointStateData)


def trajectory_reader() -> Reader:
    return Reader(trajectory_layout, TrajectoryData)
