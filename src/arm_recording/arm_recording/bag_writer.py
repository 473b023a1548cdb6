"""A rosbag2-compatible MCAP bag writer that takes raw CDR bytes (no rclpy needed).

The bag it makes is what ``ros2 bag record -s mcap`` (Jazzy) makes, so ``ros2 bag info/play``,
``rosbags``, ``mcap_ros2`` and Foxglove read it:

* ``<bag_dir>/<bag_dir.name>_0.mcap`` with header profile ``ros2``;
* one schema per type: name ``pkg/msg/Type``, encoding ``ros2msg``, data the complete definition
  (see :mod:`arm_recording.message_definitions`);
* one channel per topic: message encoding ``cdr``, metadata ``offered_qos_profiles`` (a YAML list
  of QoS profiles) and ``topic_type_hash`` (``RIHS01_...``);
* a metadata record ``rosbag2`` whose key ``serialized_metadata`` holds the bag metadata (the
  mapping found under ``rosbag2_bagfile_information`` in ``metadata.yaml``, which is what rosbag2
  stores there);
* ``<bag_dir>/metadata.yaml`` in the version 9 layout.

Kill safety: messages go into small zstd chunks (``storage_chunk_size`` bytes before
compression) and every finished chunk is handed to the OS at once (unbuffered file), so a
SIGKILLed recording keeps every chunk finished before the kill; :meth:`BagWriter.flush` closes
the current chunk on demand. ``metadata.yaml`` is written when the bag opens, again whenever a
topic is added or the writer is flushed, and for good on :meth:`BagWriter.close`; it is replaced
atomically so a kill never leaves half a file. A full disk: the failed write is cut back, so the file
ends at its last complete record, and :meth:`BagWriter.abandon` frees a small reserve kept beside the
file to write a ``metadata.yaml`` that counts the messages of the finished chunks. A killed bag has no MCAP summary/footer: read it
with :func:`arm_recording.bag_reader.read_bag` (``rosbags`` refuses MCAP files without a footer).
"""
from __future__ import annotations

import os
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml
from .mcap_file import McapFile
from .message_definitions import MessageDefinition, message_definition

METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
LIBRARY = "arm_recording.bag_writer/0.2.0"
DEFAULT_CHUNK_SIZE = 128 * 1024
# Room kept on the bag's disk: when the disk fills up, freeing it lets the writer describe what the file holds
# (metadata.yaml) and the launcher write its own small files.
DISK_RESERVE_BYTES = 256 * 1024
RESERVE_NAME = ".disk_reserve"
LOST_RECORD = "arm_recording_lost"   # metadata record: topic -> messages DDS reported lost to the recorder
_EMPTY_START_NS = 2**63 - 1  # rosbag2 starts from time_point::max() until a message arrives

# rmw's RMW_DURATION_INFINITE, the value discovery reports for "no deadline/lifespan/lease".
INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}

# Names rosbag2 (rmw_qos_*_policy_to_str) writes in metadata version 9, with the rmw enum values.
_HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
_RELIABILITY = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown",
                4: "best_available"}
_DURABILITY = {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown",
               4: "best_available"}
_LIVELINESS = {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown",
               5: "best_available"}


# ---------------------------------------------------------------------------------------------
# QoS profiles
# ---------------------------------------------------------------------------------------------

def _policy(value: Any, names: Mapping[int, str], what: str) -> str:
    """A policy given as a name ("reliable"), an rmw enum int, or an enum (``.name``)."""
    if isinstance(value, bool):
        raise ValueError(f"{what}: {value!r} is not a QoS policy")
    if isinstance(value, int):
        if value not in names:
            raise ValueError(f"{what}: unknown rmw value {value}")
        return names[value]
    name = getattr(value, "name", value)  # rclpy's ReliabilityPolicy.RELIABLE etc.
    if not isinstance(name, str) or name.lower() not in names.values():
        raise ValueError(f"{what}: {value!r} is not one of {sorted(names.values())}")
    return name.lower()


def _duration(ns: int | None) -> dict[str, int]:
    if ns is None or ns >= 9223372036854775807:
        return dict(INFINITE_DURATION)
    if ns < 0:
        raise ValueError(f"negative QoS duration {ns} ns")
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def qos_profile(reliability: Any = "reliable", durability: Any = "volatile",
                history: Any = "keep_last", depth: int = 10, *,
                deadline_ns: int | None = None, lifespan_ns: int | None = None,
                liveliness: Any = "automatic", liveliness_lease_duration_ns: int | None = None,
                avoid_ros_namespace_conventions: bool = False) -> dict[str, Any]:
    """One QoS profile as rosbag2 (metadata version 9) stores it; ``None`` durations = infinite."""
    return {
        "history": _policy(history, _HISTORY, "history"),
        "depth": int(depth),
        "reliability": _policy(reliability, _RELIABILITY, "reliability"),
        "durability": _policy(durability, _DURABILITY, "durability"),
        "deadline": _duration(deadline_ns),
        "lifespan": _duration(lifespan_ns),
        "liveliness": _policy(liveliness, _LIVELINESS, "liveliness"),
        "liveliness_lease_duration": _duration(liveliness_lease_duration_ns),
        "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions),
    }


def qos_profile_from_rclpy(profile: Any) -> dict[str, Any]:
    """Convert an ``rclpy.qos.QoSProfile`` (e.g. from ``get_publishers_info_by_topic``).

    Duck-typed, so this module never imports rclpy. ``ros2 bag record`` stores exactly these
    discovered profiles (history ``unknown`` and depth 0: discovery does not carry them).
    """
    return qos_profile(
        profile.reliability, profile.durability, profile.history, profile.depth,
        deadline_ns=profile.deadline.nanoseconds, lifespan_ns=profile.lifespan.nanoseconds,
        liveliness=profile.liveliness,
        liveliness_lease_duration_ns=profile.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def dump_qos_profiles(profiles: Iterable[Mapping[str, Any]]) -> str:
    """The ``offered_qos_profiles`` string of a list of profiles (layout of yaml-cpp's Dump)."""
    profiles = list(profiles)
    return "\n".join(_emit(profiles, 0)) if profiles else "[]"


def qos_profiles_yaml(reliability: Any = "reliable", durability: Any = "volatile",
                      history: Any = "keep_last", depth: int = 10, **more: Any) -> str:
    """``offered_qos_profiles`` YAML for a list of one profile (see :func:`qos_profile`).

    The same string goes into the MCAP channel metadata and, as the list it encodes, into
    ``metadata.yaml``; rosbags silently yields no messages when the two differ.
    """
    return dump_qos_profiles([qos_profile(reliability, durability, history, depth, **more)])


# ---------------------------------------------------------------------------------------------
# A tiny block-style YAML emitter in yaml-cpp's layout (what rosbag2's metadata.yaml looks like)
# ---------------------------------------------------------------------------------------------

_PLAIN = re.compile(r"[A-Za-z_/][A-Za-z0-9_/.\-]*")
_YAML_WORDS = {"true", "false", "yes", "no", "on", "off", "null", "y", "n"}


def _scalar(value: Any) -> str:
    if value is None:
        return "~"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        if _PLAIN.fullmatch(value) and value.lower() not in _YAML_WORDS:
            return value
        return _quote(value)
    raise TypeError(f"cannot write {type(value).__name__} into bag metadata")


def _quote(text: str) -> str:
    # A double-quoted YAML scalar with JSON-style escapes (a subset of YAML's escapes).
    out = ['"']
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\x{ord(ch):02x}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _emit(node: Any, indent: int) -> list[str]:
    """Lines of ``node`` in block style, ``indent`` spaces deep."""
    pad = " " * indent
    lines: list[str] = []
    if isinstance(node, Mapping):
        for key, value in node.items():
            if isinstance(value, (Mapping, list)) and value:
                lines.append(f"{pad}{_scalar(key)}:")
                # yaml-cpp indents a sequence under a key by two more spaces, like a mapping.
                lines.extend(_emit(value, indent + 2))
            elif isinstance(value, (Mapping, list)):
                lines.append(f"{pad}{_scalar(key)}: {'{}' if isinstance(value, Mapping) else '[]'}")
            else:
                lines.append(f"{pad}{_scalar(key)}: {_scalar(value)}")
    elif isinstance(node, list):
        for item in node:
            if isinstance(item, (Mapping, list)) and item:
                inner = _emit(item, indent + 2)
                lines.append(f"{pad}- {inner[0][indent + 2:]}")
                lines.extend(inner[1:])
            elif isinstance(item, (Mapping, list)):
                lines.append(f"{pad}- {'{}' if isinstance(item, Mapping) else '[]'}")
            else:
                lines.append(f"{pad}- {_scalar(item)}")
    else:
        lines.append(pad + _scalar(node))
    return lines


def _parse_qos(text: str) -> list[dict[str, Any]]:
    """Check an ``offered_qos_profiles`` string and return the list it encodes."""
    try:
        profiles = yaml.safe_load(text) if text else []
    except yaml.YAMLError as err:
        raise ValueError(f"offered_qos_profiles is not YAML: {err}") from None
    if profiles is None:
        profiles = []
    if not isinstance(profiles, list) or not all(isinstance(p, dict) for p in profiles):
        raise ValueError("offered_qos_profiles must be a YAML list of mappings "
                         "(metadata version 9); build it with qos_profiles_yaml()")
    # Whatever we write into metadata.yaml must read back as exactly this list.
    if yaml.safe_load("\n".join(_emit({"q": profiles}, 0)))["q"] != profiles:
        raise ValueError(f"offered_qos_profiles has values metadata.yaml cannot carry: {text!r}")
    return profiles


# ---------------------------------------------------------------------------------------------
# The writer
# ---------------------------------------------------------------------------------------------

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


@dataclass
class _Topic:
    name: str
    type_name: str
    qos_yaml: str
    qos: list[dict[str, Any]]
    type_hash: str
    channel_id: int
    message_count: int = 0


class BagWriter:
    """Write one rosbag2 MCAP bag from raw CDR messages.

    ``bag_dir`` is created (its parents too); the bag file inside must not exist yet.
    ``storage_chunk_size`` is the uncompressed size at which a zstd chunk is closed: smaller
    chunks lose less on a kill and compress a little worse. ``custom_data`` goes to the
    ``custom_data`` field of the bag metadata (string keys and values, like rosbag2's).
    ``prefixes`` overrides ``AMENT_PREFIX_PATH`` for finding message definitions.
    """

    def __init__(self, bag_dir: Path | str, storage_chunk_size: int = DEFAULT_CHUNK_SIZE, *,
                 custom_data: Mapping[str, str] | None = None, ros_distro: str = ROS_DISTRO,
                 prefixes: Iterable[str] | None = None):
        if storage_chunk_size < 1024:
            raise ValueError(f"storage_chunk_size {storage_chunk_size} is below 1 KiB")
        self.bag_dir = Path(bag_dir)
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        self.file_name = f"{self.bag_dir.name}_0.mcap"
        self.mcap_path = self.bag_dir / self.file_name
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
        self._on_disk: tuple = ({}, 0, None, None)   # the counts of the messages in finished chunks
        self._closed = False
        self._file = _UnbufferedFile(self.mcap_path)
        self.reserve_path = self.bag_dir / RESERVE_NAME
        self.reserve_path.write_bytes(bytes(DISK_RESERVE_BYTES))
        self._writer = McapFile(self._file, storage_chunk_size)
        self._writer.start(profile="ros2", library=LIBRARY)
        self._write_metadata_yaml()  # a killed run still has one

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
            return existing.channel_id
        qos = _parse_qos(qos_profiles_yaml)
        schema_id = self._schema_ids.get(definition.type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=definition.type_name, encoding=definition.encoding,
                data=definition.text.encode("utf-8"))
            self._schema_ids[definition.type_name] = schema_id
        channel_id = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=schema_id,
            metadata={"offered_qos_profiles": qos_profiles_yaml,
                      "topic_type_hash": definition.type_hash})
        self._topics[topic] = _Topic(topic, definition.type_name, qos_profiles_yaml, qos,
                                     definition.type_hash, channel_id)
        self._channel_ids[topic] = channel_id
        self._counts[topic] = 0
        self._write_metadata_yaml()
        return channel_id

    def write(self, topic: str, raw_cdr: bytes, log_time_ns: int, publish_time_ns: int,
              sequence: int = 0) -> None:
        """Append one serialized message; ``log_time_ns`` is the receive time rosbag2 uses."""
        channel_id = self._channel_ids.get(topic)
        if channel_id is None:
            self._check_open()
            raise KeyError(f"topic {topic} was not added to the bag")
        position = self._file.tell()
        try:
            self._writer.add_message(channel_id=channel_id, log_time=log_time_ns, data=raw_cdr,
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
        if self._file.tell() != position:   # a chunk reached the disk, with every message counted so far
            self._on_disk = (dict(self._counts), self._message_count, self._start_ns, self._end_ns)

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
        self._on_disk = (dict(self._counts), self._message_count, self._start_ns, self._end_ns)

    def close(self) -> None:
        """Write the ``rosbag2`` metadata record, the MCAP summary and ``metadata.yaml``."""
        if self._closed:
            return
        position = self._file.tell()
        try:
            self._writer.add_metadata(
                "rosbag2", {"serialized_metadata": self._metadata_text(top_level=False)})
            self._writer.finish()
        except OSError:
            # A full disk: the last chunk and the summary go, so the file holds what `abandon` then describes.
            self._file.truncate(position)
            raise
        except BaseException:
            self._release()
            raise
        self._release()
        self._write_metadata_yaml()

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
        counts, self._message_count, self._start_ns, self._end_ns = self._on_disk
        self._counts = {topic: counts.get(topic, 0) for topic in self._counts}
        self._release(fsync=False)   # a failing disk may fail the fsync too
        try:
            self._write_metadata_yaml()
        except OSError:
            self.metadata_path.with_name(".metadata.yaml.tmp").unlink(missing_ok=True)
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
        """The ``rosbag2_bagfile_information`` mapping for the messages written so far."""
        count = self._message_count
        start = self._start_ns if count else _EMPTY_START_NS
        duration = (self._end_ns - self._start_ns) if count else 0
        return {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type_name,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": t.qos,
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": self._counts[t.name],
                }
                for t in self._topics.values()
            ],
            # rosbag2 writes empty strings when it does not compress (MCAP chunks are
            # compressed inside the storage plugin, which rosbag2 does not count as compression).
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [{
                "path": self.file_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }],
            "custom_data": dict(self.custom_data) or None,
            "ros_distro": self.ros_distro,
        }

    def _metadata_text(self, top_level: bool) -> str:
        info = self.bag_metadata()
        if top_level:
            return "\n".join(_emit({"rosbag2_bagfile_information": info}, 0)) + "\n"
        return "\n".join(_emit(info, 0)) + "\n"

    def _write_metadata_yaml(self) -> None:
        # Write-then-rename: a kill during the write leaves the previous complete file.
        tmp = self.metadata_path.with_name(".metadata.yaml.tmp")
        tmp.write_text(self._metadata_text(top_level=True), encoding="utf-8")
        os.replace(tmp, self.metadata_path)

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"bag {self.bag_dir} is closed")
