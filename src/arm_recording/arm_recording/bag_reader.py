"""Read a rosbag2 MCAP bag (ours or one from ``ros2 bag record``) without rclpy.

:func:`read_bag` accepts a bag directory (``metadata.yaml`` plus one or more ``.mcap`` files, in
the order ``metadata.yaml`` lists them, or by their ``_<n>`` index when it is missing) or a bare
``.mcap`` file, and decodes every message with ``mcap_ros2``'s decoder from the ``ros2msg``
schema stored in the file, so it needs no message packages either. A sqlite3 bag (``.db3``) is read
through rosbags (:mod:`arm_recording.sqlite_bag`).

Recordings that were killed have no MCAP summary or footer and may end in the middle of a
record. The reader first walks the top-level records to find the last complete one, then reads
exactly that prefix (:mod:`arm_recording.mcap_records`, CRCs checked): every chunk finished before the kill
is recovered, and ``Bag.truncated`` / ``Bag.truncation_reason`` say what was missing. A chunk that is
complete but corrupt (bad zstd data or CRC) also ends the reading of its file there, with the same flag.
"""
from __future__ import annotations

import re
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO, Callable, Iterable, Iterator

import numpy as np
import yaml
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Attachment as McapAttachment
from mcap.records import Channel, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from arm_recording import mcap_records
from arm_recording.mcap_records import RecordMessage
from arm_recording.sqlite_bag import is_sqlite_bag, read_sqlite_bag

MAGIC = b"\x89MCAP0\r\n"
_OP_FOOTER = 0x02
_OP_NAMES = {0x01: "Header", 0x02: "Footer", 0x03: "Schema", 0x04: "Channel", 0x05: "Message",
             0x06: "Chunk", 0x07: "MessageIndex", 0x08: "ChunkIndex", 0x09: "Attachment",
             0x0A: "AttachmentIndex", 0x0B: "Statistics", 0x0C: "Metadata",
             0x0D: "MetadataIndex", 0x0E: "SummaryOffset", 0x0F: "DataEnd"}


@dataclass(frozen=True)
class Attachment:
    """An MCAP attachment record (e.g. the run's scenario file)."""

    name: str
    media_type: str
    data: bytes
    log_time_ns: int
    create_time_ns: int
    file: Path


@dataclass(frozen=True)
class MetadataRecord:
    """An MCAP metadata record (e.g. resolved parameters, or rosbag2's own ``rosbag2``)."""

    name: str
    data: dict[str, str]
    file: Path


@dataclass
class Bag:
    """Everything read from one bag.

    ``messages[topic]`` lists ``(log_time_ns, decoded message)`` in log-time order (stable, so
    file order among equal times). ``undecodable[topic]`` counts messages that could not be
    decoded (no ``ros2msg`` schema, or bad data) with the first reason in ``decode_errors``.
    """

    path: Path
    files: list[Path]
    messages: dict[str, list[tuple[int, Any]]] = field(default_factory=dict)
    topic_types: dict[str, str] = field(default_factory=dict)
    attachments: list[Attachment] = field(default_factory=list)
    metadata: list[MetadataRecord] = field(default_factory=list)
    bag_metadata: dict[str, Any] | None = None  # parsed metadata.yaml, when there is one
    truncated: bool = False
    truncation_reason: str = ""
    undecodable: dict[str, int] = field(default_factory=dict)
    decode_errors: dict[str, str] = field(default_factory=dict)
    raw: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)  # topics read undecoded

    @property
    def message_counts(self) -> dict[str, int]:
        return {topic: len(items) for topic, items in self.messages.items()}

    def metadata_named(self, name: str) -> list[dict[str, str]]:
        """The maps of every metadata record called ``name``, in file order."""
        return [record.data for record in self.metadata if record.name == name]

    def attachment(self, name: str) -> Attachment:
        for item in self.attachments:
            if item.name == name:
                return item
        raise KeyError(f"no attachment {name!r} in {self.path}")


@dataclass
class _Scan:
    """Where the readable part of one MCAP file ends, and why."""

    readable_end: int
    complete: bool
    reason: str = ""


def scan_mcap(stream: BinaryIO, size: int) -> _Scan:
    """Walk the top-level records of an MCAP file without reading their bodies."""
    stream.seek(0)
    magic = stream.read(len(MAGIC))
    if magic != MAGIC:
        if MAGIC.startswith(magic):  # killed before the writer got its first bytes out
            return _Scan(0, False, f"file ends inside the opening magic ({len(magic)} bytes)")
        raise McapError("not an MCAP file (bad magic)")
    offset = len(MAGIC)
    while True:
        head = stream.read(9)
        if len(head) == 0:
            return _Scan(offset, False, f"no footer or summary: file ends after {offset} bytes, "
                                        "at a record boundary (recording stopped uncleanly)")
        if len(head) < 9:
            return _Scan(offset, False, f"file ends inside a record header at offset {offset}")
        opcode, length = struct.unpack("<BQ", head)
        name = _OP_NAMES.get(opcode)
        if name is None and opcode < 0x80:
            # 0x00 and unassigned opcodes: zero-filled or garbage tail (e.g. after a crash).
            return _Scan(offset, False, f"invalid record opcode 0x{opcode:02x} at offset {offset}")
        end = offset + 9 + length
        if end > size:
            return _Scan(offset, False, f"file ends inside a {name or 'record'} record at offset "
                                        f"{offset} ({size - offset - 9} of {length} bytes present)")
        if opcode == _OP_FOOTER:
            stream.seek(end)
            if stream.read(len(MAGIC)) != MAGIC:
                return _Scan(end, False, "footer is not followed by the closing magic")
            return _Scan(end + len(MAGIC), True)
        stream.seek(end)
        offset = end


class _Bounded:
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


def _records(path: Path) -> tuple[Iterator[Any], _Scan, Callable[[], str]]:
    """Records of the readable part of ``path``; the callable reports a late failure."""
    with open(path, "rb") as stream:
        scan = scan_mcap(stream, path.stat().st_size)
    late_error = [""]

    def generate() -> Iterator[Any]:
        if scan.readable_end == 0:
            return
        try:
            yield from mcap_records.records(path, scan.readable_end)
        except Exception as err:  # corrupt chunk (bad zstd data, CRC mismatch, ...)
            late_error[0] = f"unreadable record: {type(err).__name__}: {err}"

    return generate(), scan, lambda: late_error[0]


def _read_file(path: Path, bag: Bag, topics: set[str] | None, raw_topics: set[str] = frozenset(),
               raw_types: set[str] = frozenset()) -> None:
    """Decode one MCAP file into ``bag`` (``raw_topics``, and topics of ``raw_types``: keep the CDR bytes in
    ``bag.raw`` instead)."""
    factory = DecoderFactory()
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    decoders: dict[int, Callable[[bytes], Any] | None] = {}
    raw_channels: set[int] = set()
    records, scan, late_error = _records(path)
    for record in records:
        if type(record) is RecordMessage:
            channel = channels.get(record.channel_id)
            if channel is None:
                _undecodable(bag, f"<channel {record.channel_id}>", "message before its channel")
                continue
            if record.channel_id in raw_channels:
                bag.raw.setdefault(channel.topic, []).append((record.log_time, record.data))
                continue
            if topics is not None and channel.topic not in topics:
                continue
            if record.channel_id not in decoders:
                decoders[record.channel_id] = _decoder(factory, channel, schemas, bag)
            decode = decoders[record.channel_id]
            if decode is None:
                _undecodable(bag, channel.topic, bag.decode_errors.get(channel.topic, ""))
                continue
            try:
                message = decode(record.data)
            except Exception as err:  # bad CDR for this schema
                _undecodable(bag, channel.topic, f"{type(err).__name__}: {err}")
                continue
            bag.messages.setdefault(channel.topic, []).append((record.log_time, message))
        elif isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
            schema = schemas.get(record.schema_id)
            if record.topic in raw_topics or (schema is not None and schema.name in raw_types):
                raw_channels.add(record.id)
                bag.topic_types.setdefault(record.topic, schema.name if schema else "")
                bag.raw.setdefault(record.topic, [])
            elif topics is None or record.topic in topics:
                bag.topic_types.setdefault(record.topic, schema.name if schema else "")
                bag.messages.setdefault(record.topic, [])
        elif isinstance(record, McapAttachment):
            bag.attachments.append(Attachment(record.name, record.media_type, bytes(record.data),
                                              record.log_time, record.create_time, path))
        elif isinstance(record, Metadata):
            bag.metadata.append(MetadataRecord(record.name, dict(record.metadata), path))
    reason = late_error() or scan.reason
    if reason:
        bag.truncated = True
        note = f"{path.name}: {reason}"
        bag.truncation_reason = f"{bag.truncation_reason}; {note}" if bag.truncation_reason else note


def _decoder(factory: DecoderFactory, channel: Channel, schemas: dict[int, Schema],
             bag: Bag) -> Callable[[bytes], Any] | None:
    schema = schemas.get(channel.schema_id)
    try:
        decoder = factory.decoder_for(channel.message_encoding, schema)
    except Exception as err:  # schema text mcap_ros2 cannot parse
        bag.decode_errors.setdefault(channel.topic, f"schema: {type(err).__name__}: {err}")
        return None
    if decoder is None:
        encoding = schema.encoding if schema else "none"
        bag.decode_errors.setdefault(
            channel.topic, f"no decoder for message encoding {channel.message_encoding!r} "
                           f"with schema encoding {encoding!r} (only cdr + ros2msg)")
    return decoder


def _undecodable(bag: Bag, topic: str, reason: str) -> None:
    bag.undecodable[topic] = bag.undecodable.get(topic, 0) + 1
    bag.decode_errors.setdefault(topic, reason)


def _file_index(path: Path) -> tuple[int, str]:
    match = re.search(r"_(\d+)\.mcap$", path.name)
    return (int(match.group(1)) if match else -1, path.name)


def _bag_information(metadata_file: Path) -> dict[str, Any] | None:
    """The ``rosbag2_bagfile_information`` mapping of a metadata.yaml (None when there is none); ValueError
    naming the file when it is not one."""
    if not metadata_file.exists():
        return None
    try:
        info = (yaml.safe_load(metadata_file.read_text(encoding="utf-8")) or {}).get("rosbag2_bagfile_information")
        if info is None or isinstance(info, dict):
            return info
    except (yaml.YAMLError, UnicodeDecodeError, AttributeError):
        pass
    raise ValueError(f"{metadata_file} is not a rosbag2 metadata.yaml: repair it, or move it away to read the "
                     ".mcap files alone")


def bag_files(path: Path) -> tuple[list[Path], dict[str, Any] | None]:
    """The ``.mcap`` files of a bag directory, in order, and its parsed ``metadata.yaml``."""
    info = _bag_information(path / "metadata.yaml")
    if info:
        storage = info.get("storage_identifier", "mcap")
        if storage != "mcap":
            raise ValueError(f"{path}: storage {storage!r} is not supported (only mcap)")
        if str(info.get("compression_mode", "")).lower() == "file":
            raise ValueError(f"{path}: file-compressed bags are not supported; "
                             "decompress the .mcap.zstd files first")
        listed = [path / Path(p).name for p in info.get("relative_file_paths") or [] if isinstance(p, str) and p]
        present = [p for p in listed if p.is_file()]
        if present:
            # Files the recorder had not yet listed (killed during a split) come last.
            extra = sorted(set(path.glob("*.mcap")) - set(present), key=_file_index)
            return present + extra, info
    files = sorted(path.glob("*.mcap"), key=_file_index)
    if not files:
        raise FileNotFoundError(f"no .mcap files in {path}")
    return files, info


def read_bag(path: Path | str, topics: Iterable[str] | None = None,
             raw_topics: Iterable[str] = (), raw_types: Iterable[str] = ()) -> Bag:
    """Read and decode a bag directory or a bare ``.mcap`` file.

    ``topics`` limits decoding to those topics (all by default); ``raw_topics``, and every topic whose type
    is in ``raw_types`` (e.g. ``sensor_msgs/msg/JointState``), are not decoded but kept as CDR bytes in
    ``Bag.raw`` (for :mod:`arm_recording.cdr_arrays`), with their types in ``Bag.topic_types``. Never
    raises for a truncated file: check ``Bag.truncated``.
    """
    path = Path(path)
    wanted = set(topics) if topics is not None else None
    if is_sqlite_bag(path):   # rosbag2's sqlite3 storage (.db3), read through rosbags
        bag = Bag(path=path, files=[], bag_metadata=_bag_information(
            (path.parent if path.is_file() else path) / "metadata.yaml"))
        read_sqlite_bag(path, bag, wanted, set(raw_topics), set(raw_types))
    else:
        if path.is_dir():
            files, info = bag_files(path)
        elif path.is_file():
            files, info = [path], None
        else:
            raise FileNotFoundError(f"no bag at {path}")
        bag = Bag(path=path, files=files, bag_metadata=info)
        for file in files:
            _read_file(file, bag, wanted, set(raw_topics), set(raw_types))
    for items in list(bag.messages.values()) + list(bag.raw.values()):
        items.sort(key=lambda item: item[0])  # stable: file order among equal log times
    return bag


# ---------------------------------------------------------------------------------------------
# JointState time series
# ---------------------------------------------------------------------------------------------

@dataclass
class JointStateArrays:
    """JointState messages of one topic as arrays, one row per unique ``header.stamp``.

    Unpacks as ``stamps_s, names, position, velocity, effort``. Rows are in stamp order; a
    message whose stamp was already seen is dropped (the first one received is kept) and
    counted in ``duplicates``. Joints missing from a message, and empty ``position`` /
    ``velocity`` / ``effort`` arrays, give NaN.
    """

    stamps_s: np.ndarray
    names: list[str]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    stamps_ns: np.ndarray
    duplicates: int

    def __iter__(self) -> Iterator[Any]:
        return iter((self.stamps_s, self.names, self.position, self.velocity, self.effort))


def first_metadata(path: Path | str, name: str) -> dict[str, str] | None:
    """The first metadata record called ``name`` in a bag directory or ``.mcap`` file, or None.

    Walks the top-level records only (chunks stay compressed), so it costs milliseconds where
    :func:`read_bag` costs a decoding of every message; a truncated file is read up to its last
    complete record.
    """
    path = Path(path)
    for file in (bag_files(path)[0] if path.is_dir() else [path]):
        with open(file, "rb") as stream:
            scan = scan_mcap(stream, file.stat().st_size)
            stream.seek(0)
            try:
                for record in StreamReader(_Bounded(stream, scan.readable_end), emit_chunks=True).records:
                    if isinstance(record, Metadata) and record.name == name:
                        return dict(record.metadata)
            except (EndOfFile, McapError):
                continue
    return None


def joint_state_arrays(bag: Bag, topic: str) -> JointStateArrays:
    """Arrays of the ``sensor_msgs/msg/JointState`` messages on ``topic``, by header stamp."""
    if topic not in bag.messages:
        raise KeyError(f"topic {topic} is not in {bag.path} (topics: {sorted(bag.messages)})")
    seen: set[int] = set()
    kept: list[tuple[int, Any]] = []
    duplicates = 0
    for _, message in bag.messages[topic]:
        stamp = message.header.stamp
        stamp_ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
        if stamp_ns in seen:
            duplicates += 1
            continue
        seen.add(stamp_ns)
        kept.append((stamp_ns, message))
    kept.sort(key=lambda item: item[0])

    names: list[str] = []
    column: dict[str, int] = {}
    for _, message in kept:
        for name in message.name:
            if name not in column:
                column[name] = len(names)
                names.append(name)
    shape = (len(kept), len(names))
    arrays = {key: np.full(shape, np.nan) for key in ("position", "velocity", "effort")}
    for row, (stamp_ns, message) in enumerate(kept):
        columns = [column[name] for name in message.name]
        for key, out in arrays.items():
            values = getattr(message, key)
            if len(values) == 0:
                continue
            if len(values) != len(columns):
                raise ValueError(f"{topic} at stamp {stamp_ns} ns: {len(values)} {key} values "
                                 f"for {len(columns)} joint names")
            out[row, columns] = values
    stamps_ns = np.array([stamp for stamp, _ in kept], dtype=np.int64)
    return JointStateArrays(stamps_s=stamps_ns / 1e9, names=names, stamps_ns=stamps_ns,
                            duplicates=duplicates, **arrays)


# ---------------------------------------------------------------------------------------------
# Every message undecoded, for replay
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RecordedTopic:
    """A topic of a recording: its type (``pkg/msg/Name``) and its channel's ``offered_qos_profiles`` YAML."""

    name: str
    type: str
    offered_qos_profiles: str


def raw_messages(path: Path | str) -> tuple[dict[str, RecordedTopic], list[tuple[int, str, bytes]], str]:
    """(topics, [(log_time_ns, topic, CDR bytes)] in log-time order, truncation reason or "") of a bag
    directory or a bare ``.mcap``, read as :func:`read_bag` reads it (a killed recording up to its last chunk), or
    of a sqlite3 bag (through rosbags)."""
    path = Path(path)
    if is_sqlite_bag(path):
        return _sqlite_raw_messages(path)
    files = bag_files(path)[0] if path.is_dir() else [path]
    topics: dict[str, RecordedTopic] = {}
    out: list[tuple[int, str, bytes]] = []
    reasons = []
    for file in files:
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        records, scan, late_error = _records(file)
        for record in records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
                schema = schemas.get(record.schema_id)
                topics.setdefault(record.topic, RecordedTopic(
                    record.topic, schema.name if schema else "", record.metadata.get("offered_qos_profiles", "")))
            elif type(record) is RecordMessage and record.channel_id in channels:
                out.append((record.log_time, channels[record.channel_id].topic, record.data))
        if late_error() or scan.reason:
            reasons.append(f"{file.name}: {late_error() or scan.reason}")
    out.sort(key=lambda item: item[0])   # stable: file order among equal log times
    return topics, out, "; ".join(reasons)


def _sqlite_raw_messages(path: Path) -> tuple[dict[str, RecordedTopic], list[tuple[int, str, bytes]], str]:
    from rosbags.rosbag2 import Reader
    folder = path.parent if path.is_file() else path
    with Reader(folder) as reader:
        topics = {c.topic: RecordedTopic(c.topic, c.msgtype, _qos_yaml(c.ext.offered_qos_profiles))
                  for c in reader.connections}
        out = [(log_time, c.topic, bytes(data)) for c, log_time, data in reader.messages()]
    out.sort(key=lambda item: item[0])
    return topics, out, ""


def _qos_yaml(profiles) -> str:
    """rosbags' Qos objects as the offered_qos_profiles YAML (the policies as their rmw enum values)."""
    return yaml.safe_dump([{"history": q.history.value, "depth": int(q.depth), "reliability": q.reliability.value,
                            "durability": q.durability.value} for q in profiles or []])
