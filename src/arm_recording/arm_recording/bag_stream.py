"""The one reader of every recording: its messages streamed in log-time order, across its files, in a time slice.

    stream = BagStream("bags/run")                 # a bag directory, a bare .mcap, or a sqlite3 bag (.db3)
    for log_time_ns, topic, cdr in stream:         # undecoded, in log-time order (file order among equal times)
        stream.topics[topic].type                  # known before the topic's first message
    stream.truncation_reason                       # once read: what a killed file lacked ("" when whole)

A bag directory's files are the ones its metadata.yaml lists (``relative_file_paths``, a split recording's
``<bag>_0.mcap``, ``<bag>_1.mcap``, ...), else its ``.mcap`` files by their ``_<n>`` index; a directory of
``.db3`` files, or a ``.db3``, is rosbag2's sqlite3 storage, read through rosbags.

Memory: one chunk of each file at a time (a few tens of kB), whatever the length of the recording. The messages
of a chunk are put in order among themselves and with those of the chunks before; a message is handed on once no
later chunk can hold an earlier one (a chunk's start time is the least log time in it, and a recorder's chunks
start in order, as it stamps each message on receipt). The files of a split bag are merged the same way.

`start_ns` / `end_ns` [ns, log time] keep the messages with start_ns ≤ log time ≤ end_ns; an MCAP chunk wholly
outside them is not even decompressed. A killed recording is read up to its last complete chunk
(:mod:`arm_recording.readable_part`).
"""
from __future__ import annotations

import bisect
import heapq
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import yaml
from mcap.records import Attachment as McapAttachment
from mcap.records import Channel, Metadata, Schema

from arm_recording.mcap_records import ChunkSpan, RecordMessage
from arm_recording.readable_part import readable_records
from arm_recording.sqlite_bag import is_sqlite_bag, qos_yaml

NO_END = 2**64 - 1   # an MCAP log time is a u64


@dataclass(frozen=True)
class RecordedTopic:
    """A topic of a recording: its type (``pkg/msg/Name``) and its channel's ``offered_qos_profiles`` YAML."""

    name: str
    type: str
    offered_qos_profiles: str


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


class BagStream:
    """One pass over a recording (module docstring); iterate it once.

    ``topics`` limits the messages to those topics: names, or a test of a `RecordedTopic` (None: all). While it
    is read, ``topics_seen`` fills with every topic met (also those left out), ``schemas`` with each MCAP
    topic's schema and message encoding and ``hashes`` with its type hash, ``attachments`` and ``metadata``
    with the MCAP records, and ``orphans`` counts, per channel id, the messages that came before their channel
    (a damaged file).
    """

    def __init__(self, path: Path | str, topics: Iterable[str] | Callable[[RecordedTopic], bool] | None = None,
                 start_ns: int | None = None, end_ns: int | None = None):
        self.path = Path(path)
        names = None if topics is None or callable(topics) else set(topics)
        self._select = topics if callable(topics) else (lambda t: names is None or t.name in names)
        self.start_ns = 0 if start_ns is None else int(start_ns)
        self.end_ns = NO_END if end_ns is None else int(end_ns)
        self.sqlite = is_sqlite_bag(self.path)
        if self.sqlite:
            self.folder = self.path.parent if self.path.is_file() else self.path
            self.files, self.info = sorted(self.folder.glob("*.db3")), bag_information(self.folder / "metadata.yaml")
        elif self.path.is_dir():
            self.files, self.info = bag_files(self.path)
        elif self.path.is_file():
            self.files, self.info = [self.path], None
        else:
            raise FileNotFoundError(f"no bag at {self.path}")
        self.topics_seen: dict[str, RecordedTopic] = {}
        self.schemas: dict[str, tuple[Schema | None, str]] = {}   # topic -> (its schema, message encoding)
        self.hashes: dict[str, str] = {}                          # topic -> its channel's topic_type_hash
        self._selected: dict[str, bool] = {}
        self.attachments: list[Attachment] = []
        self.metadata: list[MetadataRecord] = []
        self.orphans: dict[int, int] = {}
        self._reasons: list[str] = []

    @property
    def truncation_reason(self) -> str:
        """What the files read so far lacked ("; "-joined per file), "" when every one was whole."""
        return "; ".join(self._reasons)

    def metadata_named(self, name: str) -> list[dict[str, str]]:
        """The maps of every metadata record called ``name`` read so far, in file order."""
        return [record.data for record in self.metadata if record.name == name]

    def __iter__(self) -> Iterator[tuple[int, str, bytes]]:
        if self.sqlite:
            return self._sqlite_messages()
        if len(self.files) == 1:
            return self._file_messages(self.files[0])
        # heapq.merge is stable: among equal log times, the earlier file's message comes first.
        return heapq.merge(*(self._file_messages(f) for f in self.files), key=_log_time)

    def _seen(self, topic: RecordedTopic) -> None:
        """A topic met: known from now on, and selected or not once for all."""
        self.topics_seen.setdefault(topic.name, topic)
        self._selected.setdefault(topic.name, bool(self._select(self.topics_seen[topic.name])))

    def selected(self, topic: str) -> bool:
        """Whether the messages of a topic met are read."""
        return self._selected.get(topic, False)

    def _file_messages(self, path: Path) -> Iterator[tuple[int, str, bytes]]:
        """One MCAP file's messages, in log-time order (module docstring): a chunk's messages wait in `pending`
        until a chunk that starts after them comes."""
        records, scan, late_error = readable_records(path, spans=True, log_range=(self.start_ns, self.end_ns))
        file = _FileRecords(self, path)
        kept, start, end = file.kept, self.start_ns, self.end_ns
        pending: list = []   # (log time, topic, data), in file order
        for record in records:
            kind = type(record)
            if kind is RecordMessage:
                topic = kept.get(record.channel_id)
                if topic is None:
                    file.orphan(record.channel_id)
                elif topic and start <= record.log_time <= end:
                    pending.append((record.log_time, topic, record.data))
            elif kind is ChunkSpan:
                if pending:
                    pending.sort(key=_log_time)   # stable: file order among equal log times
                    cut = bisect.bisect_left(pending, record.start_time, key=_log_time)
                    yield from pending[:cut]
                    del pending[:cut]
            else:
                file.other(record)
        pending.sort(key=_log_time)
        yield from pending
        reason = late_error() or scan.reason
        if reason:
            self._reasons.append(f"{path.name}: {reason}")

    def _sqlite_messages(self) -> Iterator[tuple[int, str, bytes]]:
        """A sqlite3 bag's messages, through rosbags (which reads them in log-time order)."""
        from rosbags.rosbag2 import Reader
        with Reader(self.folder) as reader:
            for c in reader.connections:
                self._seen(RecordedTopic(c.topic, c.msgtype, qos_yaml(c.ext.offered_qos_profiles)))
            wanted = [c for c in reader.connections if self._selected[c.topic]]
            if not wanted:   # rosbags reads every connection for an empty list
                return
            stop = None if self.end_ns == NO_END else self.end_ns + 1   # rosbags' stop is exclusive
            for connection, log_time, data in reader.messages(connections=wanted, start=self.start_ns, stop=stop):
                yield log_time, connection.topic, bytes(data)


def _file_index(path: Path) -> tuple[int, str]:
    match = re.search(r"_(\d+)\.mcap$", path.name)
    return (int(match.group(1)) if match else -1, path.name)


def bag_information(metadata_file: Path) -> dict[str, Any] | None:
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
    info = bag_information(path / "metadata.yaml")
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


def _log_time(item: tuple) -> int:
    return item[0]


class _FileRecords:
    """One MCAP file's schemas and channels as they come (their ids are the file's own), and its other records."""

    def __init__(self, stream: BagStream, path: Path):
        self.stream, self.path = stream, path
        self.schemas: dict[int, Schema] = {}
        self.kept: dict[int, str] = {}   # channel id -> its topic when its messages are read, else ""

    def orphan(self, channel_id: int) -> None:
        """A message of a channel not seen before it (a damaged file): counted."""
        self.stream.orphans[channel_id] = self.stream.orphans.get(channel_id, 0) + 1

    def other(self, record: Any) -> None:
        """A schema, channel, attachment or metadata record."""
        if isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            schema = self.schemas.get(record.schema_id)
            self.stream.schemas.setdefault(record.topic, (schema, record.message_encoding))
            self.stream.hashes.setdefault(record.topic, record.metadata.get("topic_type_hash", ""))
            self.stream._seen(RecordedTopic(record.topic, schema.name if schema else "",
                                            record.metadata.get("offered_qos_profiles", "")))
            self.kept[record.id] = record.topic if self.stream.selected(record.topic) else ""
        elif isinstance(record, McapAttachment):
            self.stream.attachments.append(Attachment(record.name, record.media_type, bytes(record.data),
                                                      record.log_time, record.create_time, self.path))
        elif isinstance(record, Metadata):
            self.stream.metadata.append(MetadataRecord(record.name, dict(record.metadata), self.path))
