"""A rosbag2-compatible MCAP bag writer that takes raw CDR bytes (no rclpy needed).

The bag it makes is what ``ros2 bag record -s mcap`` (Jazzy) makes, so ``ros2 bag info/play``,
``rosbags``, ``mcap_ros2`` and Foxglove read it:

* ``<bag_dir>/<bag_dir.name>_0.mcap`` with header profile ``ros2``; with a size or a duration limit, as
  ``ros2 bag record --max-bag-size / --max-bag-duration`` does, the next message past the limit opens
  ``<bag_dir.name>_1.mcap``, and so on, each file complete in itself (its own schemas, channels, summary);
* one schema per type: name ``pkg/msg/Type``, encoding ``ros2msg``, data the complete definition
  (see :mod:`arm_recording.message_definitions`);
* one channel per topic: message encoding ``cdr``, metadata ``offered_qos_profiles`` (a YAML list
  of QoS profiles: :mod:`arm_recording.qos_profiles`) and ``topic_type_hash`` (``RIHS01_...``);
* a metadata record ``rosbag2`` whose key ``serialized_metadata`` holds the bag metadata (the
  mapping found under ``rosbag2_bagfile_information`` in ``metadata.yaml``, which is what rosbag2
  stores there);
* ``<bag_dir>/metadata.yaml`` in the version 9 layout (:mod:`arm_recording.metadata_yaml`).

Kill safety: messages go into small zstd chunks (``storage_chunk_size`` bytes before
compression) and every finished chunk is handed to the OS at once (unbuffered file), so a
SIGKILLed recording keeps every chunk finished before the kill; :meth:`BagWriter.flush` closes
the current chunk on demand. ``metadata.yaml`` is written when the bag opens, again whenever a
topic is added, a file is split off or the writer is flushed, and for good on :meth:`BagWriter.close`; it
lists every file (``relative_file_paths``, ``files``), and it is replaced
atomically so a kill never leaves half a file. A full disk: the failed write is cut back, so the file
ends at its last complete record, and :meth:`BagWriter.abandon` frees a small reserve kept beside the
file to write a ``metadata.yaml`` that counts the messages of the finished chunks. A killed bag has no MCAP
summary or footer: read it with :func:`arm_recording.bag_reader.read_bag` (``rosbags`` refuses MCAP files
without a footer); the files split off before the kill are whole.

Memory: the summary of a file grows with it (an index entry per chunk), so a split bounds what the writer
holds to that of one file.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

from arm_recording import metadata_yaml
from arm_recording.mcap_file import McapFile
from arm_recording.message_definitions import MessageDefinition, message_definition
from arm_recording.qos_profiles import parse_offered_qos, qos_profiles_yaml  # noqa: F401 (add_topic's argument)

LIBRARY = "arm_recording.bag_writer/0.2.0"
DEFAULT_CHUNK_SIZE = 128 * 1024
# Room kept on the bag's disk: when the disk fills up, freeing it lets the writer describe what the file holds
# (metadata.yaml) and the launcher write its own small files.
DISK_RESERVE_BYTES = 256 * 1024
RESERVE_NAME = ".disk_reserve"
LOST_RECORD = "arm_recording_lost"   # metadata record: topic -> messages DDS reported lost to the recorder


class _UnbufferedFile:
    """Write-only file that hands every write to the OS at once.

    The mcap writer writes whole records (a finished chunk, its message indexes, an attachment),
    so there are few writes, and whatever it has written survives a SIGKILL of this process.
    """

    def __init__(self, path: Path):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._position = 0

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        try:
            while view:
                written = os.write(self._fd, view)
                view = view[written:]
        except OSError:
            # The disk is full (or failing): cut what this write got out, so the file ends at a record boundary.
            self.truncate(self._position)
            raise
        self._position += len(data)
        return len(data)

    def tell(self) -> int:
        return self._position

    def truncate(self, position: int) -> None:
        """Cut the file back to `position` (a record boundary): what a failed chunk left of itself goes."""
        os.ftruncate(self._fd, position)
        os.lseek(self._fd, position, os.SEEK_SET)
        self._position = position

    def flush(self) -> None:
        pass  # nothing is buffered in this process

    def close(self, fsync: bool = True) -> None:
        if self._fd >= 0:
            if fsync:
                os.fsync(self._fd)
            os.close(self._fd)
            self._fd = -1


@dataclass(frozen=True)
class _Topic:
    definition: MessageDefinition
    qos_profiles_yaml: str
    metadata: dict[str, Any]   # its topic_metadata in metadata.yaml

    @property
    def type_name(self) -> str:
        return self.definition.type_name


@dataclass
class _FileSpan:
    """One file of the bag: its messages' count and first and last log times [ns] (None before the first)."""

    name: str
    count: int = 0
    start_ns: int | None = None
    end_ns: int | None = None

    def add(self, log_time_ns: int) -> None:
        self.count += 1
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = log_time_ns if self.end_ns is None else max(self.end_ns, log_time_ns)

    def entry(self) -> tuple:
        return self.name, self.start_ns, self.end_ns, self.count


class BagWriter:
    """Write one rosbag2 MCAP bag from raw CDR messages.

    ``bag_dir`` is created (its parents too); the bag file inside must not exist yet.
    ``storage_chunk_size`` is the uncompressed size at which a zstd chunk is closed: smaller
    chunks lose less on a kill and compress a little worse. ``custom_data`` goes to the
    ``custom_data`` field of the bag metadata (string keys and values, like rosbag2's).
    ``prefixes`` overrides ``AMENT_PREFIX_PATH`` for finding message definitions. ``max_bag_size`` [bytes] and
    ``max_bag_duration`` [s] (0: no limit) split the bag into numbered files: a message is written into the
    next file when the current one holds ``max_bag_size`` bytes or more on disk (so a file exceeds it by at most
    one chunk), or when it comes ``max_bag_duration`` or more after the file's first message.
    """

    def __init__(self, bag_dir: Path | str, storage_chunk_size: int = DEFAULT_CHUNK_SIZE, *,
                 custom_data: Mapping[str, str] | None = None, ros_distro: str = metadata_yaml.ROS_DISTRO,
                 prefixes: Iterable[str] | None = None, max_bag_size: int = 0, max_bag_duration: float = 0.0):
        if storage_chunk_size < 1024:
            raise ValueError(f"storage_chunk_size {storage_chunk_size} is below 1 KiB")
        if max_bag_size < 0 or max_bag_duration < 0:
            raise ValueError(f"max_bag_size {max_bag_size} and max_bag_duration {max_bag_duration} must be >= 0")
        self.bag_dir = Path(bag_dir)
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        self.max_bag_size, self.max_bag_duration_ns = int(max_bag_size), round(max_bag_duration * 1e9)
        self._chunk_size = storage_chunk_size
        self._files = [_FileSpan(f"{self.bag_dir.name}_0.mcap")]   # the last is being written
        self.metadata_path = self.bag_dir / "metadata.yaml"
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self.ros_distro = ros_distro
        self._prefixes = tuple(prefixes) if prefixes is not None else None
        self._topics: dict[str, _Topic] = {}
        self._channel_ids: dict[str, int] = {}  # topic -> channel id, for the hot path
        self._counts: dict[str, int] = {}  # topic -> messages written
        self._schema_ids: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns: int | None = None
        self._message_count = 0
        self._closed = False
        self._open_file()
        self._remember_on_disk()   # the counts of the messages in finished chunks
        self.reserve_path = self.bag_dir / RESERVE_NAME
        self.reserve_path.write_bytes(bytes(DISK_RESERVE_BYTES))
        self._write_metadata_yaml()  # a killed run still has one

    @property
    def file_name(self) -> str:
        """The name of the file being written."""
        return self._files[-1].name

    @property
    def mcap_path(self) -> Path:
        """The file being written."""
        return self.bag_dir / self.file_name

    @property
    def files(self) -> list[Path]:
        """Every file of the bag so far, in order."""
        return [self.bag_dir / f.name for f in self._files]

    def _open_file(self) -> None:
        """Start the file `self._files[-1]` names, with a schema and a channel for every topic so far."""
        self._file = _UnbufferedFile(self.mcap_path)
        self._writer = McapFile(self._file, self._chunk_size)
        self._writer.start(profile="ros2", library=LIBRARY)
        self._schema_ids, self._channel_ids = {}, {}
        for topic, about in self._topics.items():
            self._register(topic, about)

    # -- topics and messages -------------------------------------------------------------

    def add_topic(self, topic: str, type_name: str, qos_profiles_yaml: str, *,
                  definition: MessageDefinition | None = None) -> int:
        """Declare ``topic`` of ``type_name`` (``pkg/msg/Type``) and return its channel id.

        ``qos_profiles_yaml`` is the ``offered_qos_profiles`` string (see
        :func:`qos_profiles_yaml`). ``definition`` overrides the lookup in the ament index.
        Adding the same topic again with the same type returns the existing channel.
        """
        self._check_open()
        if definition is None:
            definition = message_definition(type_name, self._prefixes)
        existing = self._topics.get(topic)
        if existing is not None:
            if existing.type_name != definition.type_name:
                raise ValueError(f"topic {topic} is already recorded as {existing.type_name}, "
                                 f"not {definition.type_name}")
            return self._channel_ids[topic]
        about = _Topic(definition, qos_profiles_yaml, metadata_yaml.topic_metadata(
            topic, definition.type_name, parse_offered_qos(qos_profiles_yaml), definition.type_hash))
        channel_id = self._register(topic, about)
        self._topics[topic] = about
        self._counts[topic] = 0
        self._write_metadata_yaml()
        return channel_id

    def _register(self, topic: str, about: _Topic) -> int:
        """The topic's channel (and its type's schema, once a file) in the file being written."""
        definition = about.definition
        schema_id = self._schema_ids.get(definition.type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=definition.type_name, encoding=definition.encoding,
                data=definition.text.encode("utf-8"))
            self._schema_ids[definition.type_name] = schema_id
        channel_id = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=schema_id,
            metadata={"offered_qos_profiles": about.qos_profiles_yaml, "topic_type_hash": definition.type_hash})
        self._channel_ids[topic] = channel_id
        return channel_id

    def write(self, topic: str, raw_cdr: bytes, log_time_ns: int, publish_time_ns: int,
              sequence: int = 0) -> None:
        """Append one serialized message; ``log_time_ns`` is the receive time rosbag2 uses. Past a limit, it goes
        into the next file (class docstring)."""
        if topic not in self._channel_ids:
            self._check_open()
            raise KeyError(f"topic {topic} was not added to the bag")
        if self._is_full(log_time_ns):
            self.split()
        position = self._file.tell()
        try:
            self._writer.add_message(channel_id=self._channel_ids[topic], log_time=log_time_ns, data=raw_cdr,
                                     publish_time=publish_time_ns, sequence=sequence)
        except OSError:   # a chunk is written with its message indexes: none of it stays, so the counts hold
            self._file.truncate(position)
            raise
        self._counts[topic] += 1
        self._message_count += 1
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        if self._end_ns is None or log_time_ns > self._end_ns:
            self._end_ns = log_time_ns
        self._files[-1].add(log_time_ns)
        if self._file.tell() != position:   # a chunk reached the disk, with every message counted so far
            self._remember_on_disk()

    def _is_full(self, log_time_ns: int) -> bool:
        """Whether the file being written has reached a limit (by its size on disk, or by `log_time_ns`)."""
        current = self._files[-1]
        if self.max_bag_size and self._file.tell() >= self.max_bag_size:
            return True
        return bool(self.max_bag_duration_ns and current.start_ns is not None
                    and log_time_ns - current.start_ns >= self.max_bag_duration_ns)

    def split(self) -> None:
        """Close the file being written (complete, with its summary) and go on in the next one."""
        self._check_open()
        self._finish_file()
        self._file.close()
        self._files.append(_FileSpan(f"{self.bag_dir.name}_{len(self._files)}.mcap"))
        self._open_file()
        self._remember_on_disk()
        self._write_metadata_yaml()

    def _remember_on_disk(self) -> None:
        """What the files hold now: every message counted so far (what `abandon` describes after a failure)."""
        current = self._files[-1]
        self._on_disk = (dict(self._counts), self._message_count, self._start_ns, self._end_ns,
                         _FileSpan(current.name, current.count, current.start_ns, current.end_ns))

    # -- self-description ------------------------------------------------------------------

    def add_attachment(self, name: str, media_type: str, data: bytes, *,
                       log_time_ns: int | None = None, create_time_ns: int | None = None) -> None:
        """Store a file in the bag (e.g. the scenario YAML); written to disk at once."""
        self._check_open()
        now = time.time_ns()
        self._writer.add_attachment(
            create_time=now if create_time_ns is None else create_time_ns,
            log_time=now if log_time_ns is None else log_time_ns,
            name=name, media_type=media_type, data=bytes(data))

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Store a named string-to-string map (e.g. resolved parameters); written at once."""
        self._check_open()
        if name == "rosbag2":
            raise ValueError("the metadata name 'rosbag2' is reserved for the bag metadata")
        self._writer.add_metadata(name, {str(k): str(v) for k, v in data.items()})

    # -- durability and closing ------------------------------------------------------------

    def flush(self) -> None:
        """Close the current chunk (so a later kill keeps it) and refresh ``metadata.yaml``."""
        self._check_open()
        self._finish_chunk()
        self._write_metadata_yaml()

    def _finish_chunk(self) -> None:
        """Write the chunk in progress; then every message counted is on disk (what `abandon` describes)."""
        position = self._file.tell()
        try:
            self._writer.flush()
        except OSError:
            self._file.truncate(position)
            raise
        self._remember_on_disk()

    def close(self) -> None:
        """Write the ``rosbag2`` metadata record, the MCAP summary and ``metadata.yaml``."""
        if self._closed:
            return
        try:
            self._finish_file()
        except BaseException as err:
            if not isinstance(err, OSError):
                self._release()
            raise
        self._release()
        self._write_metadata_yaml()

    def _finish_file(self) -> None:
        """The file being written, completed: its ``rosbag2`` record and its summary. A full disk (OSError): the
        last chunk and the summary go, so the file holds what `abandon` then describes."""
        position = self._file.tell()
        try:
            self._writer.add_metadata(
                "rosbag2", {"serialized_metadata": metadata_yaml.serialized_metadata(self.bag_metadata())})
            self._writer.finish()
        except OSError:
            self._file.truncate(position)
            raise

    def _release(self, fsync: bool = True) -> None:
        self._closed = True
        self._channel_ids = {}  # so write() after close raises instead of writing nowhere
        self._file.close(fsync)
        self.reserve_path.unlink(missing_ok=True)

    def abandon(self) -> bool:
        """After a write failed (the disk is full): stop writing, and leave the file as it is on disk, cut at its
        last complete record (readable as a killed recording is), with a metadata.yaml that counts what it holds.
        False when even that small file could not be written."""
        if self._closed:
            return True
        counts, self._message_count, self._start_ns, self._end_ns, self._files[-1] = self._on_disk
        self._counts = {topic: counts.get(topic, 0) for topic in self._counts}
        self._release(fsync=False)   # a failing disk may fail the fsync too
        try:
            self._write_metadata_yaml()
        except OSError:
            self.metadata_path.with_name(metadata_yaml.TMP_NAME).unlink(missing_ok=True)
            return False
        return True

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def message_count(self) -> int:
        return self._message_count

    def topic_message_counts(self) -> dict[str, int]:
        return dict(self._counts)

    # -- metadata ------------------------------------------------------------------------

    def bag_metadata(self) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` mapping for the messages written so far, in every file."""
        return metadata_yaml.bagfile_information(
            [f.entry() for f in self._files], [(t.metadata, self._counts[name]) for name, t in self._topics.items()],
            self._start_ns, self._end_ns, self.custom_data, self.ros_distro)

    def _write_metadata_yaml(self) -> None:
        metadata_yaml.write_file(self.metadata_path, self.bag_metadata())

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"bag {self.bag_dir} is closed")
