"""rosbag2's metadata.yaml: the mapping that describes a bag, and its text in the layout yaml-cpp writes.

rosbag2 (Jazzy, metadata version 9) writes ``metadata.yaml`` with yaml-cpp's emitter, in block style: a
mapping's values under their key two spaces deeper, a sequence's items as ``- `` lines two spaces deeper than
their key, a nested mapping in a sequence item starting on the ``- `` line, empty collections as ``{}`` and
``[]``, and null as ``~``. The same text without the top-level key goes into the MCAP metadata record
``rosbag2`` (``serialized_metadata``). Only what a bag's metadata holds can be written: mappings, lists,
strings, integers, booleans and None.

A string is written plain when YAML reads it back as that string (a name such as ``/joint_states`` or
``sensor_msgs/msg/JointState``), else double-quoted with backslash escapes.
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any, Iterable, Mapping

METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
TOP_KEY = "rosbag2_bagfile_information"
EMPTY_START_NS = 2**63 - 1   # rosbag2 starts from time_point::max() until a message arrives
TMP_NAME = ".metadata.yaml.tmp"

_PLAIN = re.compile(r"[A-Za-z_/][A-Za-z0-9_/.\-]*")
# Plain words YAML 1.1 reads as booleans or null: a string spelled so must be quoted.
_YAML_WORDS = {"true", "false", "yes", "no", "on", "off", "null", "y", "n"}
# YAML 1.1's line breaks beyond LF and CR (NEL, LS, PS), and the characters it does not allow in a stream (the
# C1 controls, U+FFFE, U+FFFF): written as they are, a reader would break the line there or refuse the file.
_UNREADABLE = re.compile("[\u0080-\u009f\u2028\u2029\ufffe\uffff]")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t"}


def topic_metadata(name: str, type_name: str, qos: list, type_hash: str) -> dict[str, Any]:
    """One topic's ``topic_metadata``: its name, ``pkg/msg/Type``, offered QoS profiles and type hash."""
    return {"name": name, "type": type_name, "serialization_format": "cdr", "offered_qos_profiles": qos,
            "type_description_hash": type_hash}


def bagfile_information(files: list[tuple[str, int | None, int | None, int]], topics: Iterable[tuple[dict, int]],
                        start_ns: int | None, end_ns: int | None, custom_data: Mapping[str, str],
                        ros_distro: str) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of a bag.

    `files` are its files in order, each (name, first log time, last log time [ns] or None, message count);
    `topics` (topic_metadata, message count) pairs; `start_ns` and `end_ns` the bag's first and last log times
    [ns] (None before the first message). duration = end − start [ns], of the bag and of each file; an empty bag
    or file starts at ``EMPTY_START_NS`` and lasts 0.
    """
    topics = [{"topic_metadata": meta, "message_count": count} for meta, count in topics]
    count = sum(t["message_count"] for t in topics)
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        **_span(start_ns, end_ns, count),
        "message_count": count,
        "topics_with_message_count": topics,
        # rosbag2 writes empty strings when it does not compress: an MCAP's chunks are compressed inside
        # its storage plugin, which rosbag2 does not count as compression.
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [name for name, *_ in files],
        "files": [{"path": name, **_span(start, end, n, starting_first=True), "message_count": n}
                  for name, start, end, n in files],
        "custom_data": dict(custom_data) or None,
        "ros_distro": ros_distro,
    }


def _span(start_ns: int | None, end_ns: int | None, count: int, starting_first: bool = False) -> dict[str, Any]:
    """``duration`` and ``starting_time`` of messages logged from start_ns to end_ns [ns] (the empty rule when
    count is 0); a file's entry names its starting time first, as rosbag2 writes it."""
    duration = {"nanoseconds": end_ns - start_ns if count else 0}
    starting = {"nanoseconds_since_epoch": start_ns if count else EMPTY_START_NS}
    return {"starting_time": starting, "duration": duration} if starting_first else \
        {"duration": duration, "starting_time": starting}


def file_text(info: Mapping[str, Any]) -> str:
    """The text of metadata.yaml: `info` under ``rosbag2_bagfile_information``."""
    return dump({TOP_KEY: info}) + "\n"


def serialized_metadata(info: Mapping[str, Any]) -> str:
    """The text of the ``rosbag2`` MCAP metadata record: `info` itself, at the top level."""
    return dump(info) + "\n"


def write_file(path: Path, info: Mapping[str, Any]) -> None:
    """Write metadata.yaml at `path`; a kill during the write leaves the previous complete file (written
    beside it under TMP_NAME, then renamed over it)."""
    tmp = Path(path).with_name(TMP_NAME)
    tmp.write_text(file_text(info), encoding="utf-8")
    os.replace(tmp, path)


def dump(node: Any) -> str:
    """`node` in block style (no newline at the end)."""
    return "\n".join(_lines(node, 0))


def scalar(value: Any) -> str:
    """One scalar: ``~`` for None, ``true``/``false``, an integer, or a string (plain or double-quoted)."""
    if value is None:
        return "~"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        if _PLAIN.fullmatch(value) and value.lower() not in _YAML_WORDS:
            return value
        return quote(value)
    raise TypeError(f"cannot write {type(value).__name__} into bag metadata")


def quote(text: str) -> str:
    """A double-quoted YAML scalar: quote, backslash, newline and tab escaped, other control characters as
    ``\\xNN``, and what YAML would read as a line break or refuse as unprintable as ``\\uNNNN``."""
    return '"' + "".join(_escaped(ch) for ch in text) + '"'


def _escaped(ch: str) -> str:
    if ch in _ESCAPES:
        return _ESCAPES[ch]
    if ord(ch) < 0x20 or ord(ch) == 0x7F:
        return f"\\x{ord(ch):02x}"
    if _UNREADABLE.match(ch):
        return f"\\u{ord(ch):04x}"
    return ch


def _empty(value: Any) -> str:
    return "{}" if isinstance(value, Mapping) else "[]"


def _is_collection(value: Any) -> bool:
    return isinstance(value, (Mapping, list))


def _lines(node: Any, indent: int) -> list[str]:
    """The lines of `node`, `indent` spaces deep."""
    if isinstance(node, Mapping):
        return [line for key, value in node.items() for line in _entry(f"{scalar(key)}:", value, indent, True)]
    if isinstance(node, list):
        return [line for item in node for line in _entry("-", item, indent, False)]
    return [scalar(node)]   # a bare scalar is a whole document: a collection's scalars are _entry's


def _entry(head: str, value: Any, indent: int, keyed: bool) -> list[str]:
    """A mapping's entry (``key:``) or a sequence's item (``-``) and its value, `indent` spaces deep."""
    pad = " " * indent
    if not _is_collection(value):
        return [f"{pad}{head} {scalar(value)}"]
    if not value:
        return [f"{pad}{head} {_empty(value)}"]
    inner = _lines(value, indent + 2)
    if keyed:   # yaml-cpp puts a key's collection on the next lines, a sequence under a key too
        return [pad + head, *inner]
    return [f"{pad}- {inner[0][indent + 2:]}", *inner[1:]]   # an item's collection starts on its "- " line
