"""Read a recording (ours or one from ``ros2 bag record``) without rclpy, decoded or as arrays.

:func:`read_bag` reads a bag directory (``metadata.yaml`` plus one or more ``.mcap`` files, in the order
``metadata.yaml`` lists them, or by their ``_<n>`` index when it is missing), a bare ``.mcap`` file or a
sqlite3 bag (``.db3``) through the one reader of every recording, :class:`arm_recording.bag_stream.BagStream`,
and decodes every message with ``mcap_ros2``'s decoder from the ``ros2msg`` schema stored in the file (a
sqlite3 bag's with rosbags' Jazzy type store), so it needs no message packages either.

Recordings that were killed have no MCAP summary or footer and may end in the middle of a
record. The reader reads each file's readable part (:mod:`arm_recording.readable_part`): every chunk
finished before the kill is recovered, and ``Bag.truncated`` / ``Bag.truncation_reason`` say what was
missing. A chunk that is complete but corrupt (bad zstd data or CRC) also ends the reading of its file
there, with the same flag.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import numpy as np
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Metadata
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from arm_recording.bag_stream import (Attachment, BagStream, MetadataRecord, RecordedTopic,  # noqa: F401
                                      bag_files, bag_information)
from arm_recording.readable_part import Bounded, scan_mcap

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


class Decoding:
    """Each topic's decoder, made at its first message: mcap_ros2's from the file's schema, or rosbags' Jazzy type
    store for a sqlite3 bag."""

    def __init__(self, bag: Bag, stream: BagStream):
        self.bag, self.stream = bag, stream
        self.factory = DecoderFactory()
        self.decoders: dict[str, Callable[[bytes], Any] | None] = {}
        self.store = None
        if stream.sqlite:
            from rosbags.typesys import Stores, get_typestore
            self.store = get_typestore(Stores.ROS2_JAZZY)

    def message(self, log_time: int, topic: str, data: bytes) -> None:
        """A message decoded, or counted as undecodable with the reason."""
        bag = self.bag
        if topic not in self.decoders:
            self.decoders[topic] = self._decoder(topic)
        decode = self.decoders[topic]
        if decode is None:
            _undecodable(bag, topic, bag.decode_errors.get(topic, ""))
            return
        try:
            message = decode(data)
        except Exception as err:  # bad CDR for this schema, or a type the store lacks
            _undecodable(bag, topic, f"{type(err).__name__}: {err}")
            return
        bag.messages.setdefault(topic, []).append((log_time, message))

    def _decoder(self, topic: str) -> Callable[[bytes], Any] | None:
        if self.store is not None:
            type_name = self.stream.topics_seen[topic].type
            return lambda data: self.store.deserialize_cdr(data, type_name)
        schema, encoding = self.stream.schemas[topic]
        try:
            decoder = self.factory.decoder_for(encoding, schema)
        except Exception as err:  # schema text mcap_ros2 cannot parse
            self.bag.decode_errors.setdefault(topic, f"schema: {type(err).__name__}: {err}")
            return None
        if decoder is None:
            self.bag.decode_errors.setdefault(
                topic, f"no decoder for message encoding {encoding!r} with schema encoding "
                       f"{schema.encoding if schema else 'none'!r} (only cdr + ros2msg)")
        return decoder


def _undecodable(bag: Bag, topic: str, reason: str) -> None:
    bag.undecodable[topic] = bag.undecodable.get(topic, 0) + 1
    bag.decode_errors.setdefault(topic, reason)


def read_bag(path: Path | str, topics: Iterable[str] | None = None,
             raw_topics: Iterable[str] = (), raw_types: Iterable[str] = (), start_ns: int | None = None,
             end_ns: int | None = None, keep_raw: Callable[[bytes], bool] | None = None) -> Bag:
    """Read and decode a bag directory, a bare ``.mcap`` file or a sqlite3 bag.

    ``topics`` limits decoding to those topics (all by default); ``raw_topics``, and every topic whose type
    is in ``raw_types`` (e.g. ``sensor_msgs/msg/JointState``), are not decoded but kept as CDR bytes in
    ``Bag.raw`` (for :mod:`arm_recording.cdr_arrays`), with their types in ``Bag.topic_types``. ``start_ns`` /
    ``end_ns``: only the messages logged in that slice [ns] (`BagStream`). ``keep_raw(cdr)``: only the raw
    messages it keeps (e.g. by their header stamp). Never raises for a truncated file: check ``Bag.truncated``.
    """
    wanted, raw_topics, raw_types = (set(topics) if topics is not None else None), set(raw_topics), set(raw_types)

    def is_raw(t: RecordedTopic) -> bool:
        return t.name in raw_topics or t.type in raw_types

    stream = BagStream(path, lambda t: is_raw(t) or wanted is None or t.name in wanted, start_ns, end_ns)
    bag = Bag(path=Path(path), files=stream.files, bag_metadata=stream.info)
    decoding = Decoding(bag, stream)
    raw: dict[str, bool] = {}
    for log_time, topic, data in stream:
        if topic not in raw:
            raw[topic] = is_raw(stream.topics_seen[topic])
        if raw[topic]:
            if keep_raw is None or keep_raw(data):
                bag.raw.setdefault(topic, []).append((log_time, data))
        else:
            decoding.message(log_time, topic, data)
    for topic in stream.topics_seen.values():   # a selected topic without messages is there, empty
        if stream.selected(topic.name):
            bag.topic_types.setdefault(topic.name, topic.type)
            (bag.raw if is_raw(topic) else bag.messages).setdefault(topic.name, [])
    for channel_id, n in stream.orphans.items():
        for _ in range(n):
            _undecodable(bag, f"<channel {channel_id}>", "message before its channel")
    bag.attachments, bag.metadata = stream.attachments, stream.metadata
    bag.truncated, bag.truncation_reason = bool(stream.truncation_reason), stream.truncation_reason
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
                for record in StreamReader(Bounded(stream, scan.readable_end), emit_chunks=True).records:
                    if isinstance(record, Metadata) and record.name == name:
                        return dict(record.metadata)
            except (EndOfFile, McapError):
                continue
    return None


def joint_state_arrays(bag: Bag, topic: str) -> JointStateArrays:
    """Arrays of the ``sensor_msgs/msg/JointState`` messages on ``topic``, by header stamp."""
    if topic not in bag.messages:
        raise KeyError(f"topic {topic} is not in {bag.path} (topics: {sorted(bag.messages)})")
    kept, duplicates = _first_of_each_stamp(bag.messages[topic])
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


def _first_of_each_stamp(messages: list[tuple[int, Any]]) -> tuple[list[tuple[int, Any]], int]:
    """([(stamp_ns, message)] of the first message of each header stamp, in stamp order; how many were left
    out as later copies of a stamp)."""
    seen: set[int] = set()
    kept: list[tuple[int, Any]] = []
    for _, message in messages:
        stamp = message.header.stamp
        stamp_ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
        if stamp_ns not in seen:
            seen.add(stamp_ns)
            kept.append((stamp_ns, message))
    kept.sort(key=lambda item: item[0])
    return kept, len(messages) - len(kept)
