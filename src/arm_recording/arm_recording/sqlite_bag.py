"""Read a rosbag2 sqlite3 bag (`.db3`, rosbag2's default storage before Jazzy) into the same `Bag` as an MCAP.

rosbags reads the storage; the per-step topics stay CDR bytes (`arm_recording.cdr_arrays` reads them as it
reads an MCAP's), and the others are decoded with rosbags' Jazzy type store, whose messages have the field
names mcap_ros2's have. A db3 bag has no MCAP metadata records: what describes the run travels on its
/arm/run_description topic (arm_common.run_description).
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable


def is_sqlite_bag(path: Path) -> bool:
    """A `.db3` file, or a bag directory whose storage is sqlite3."""
    if path.is_file():
        return path.suffix == ".db3"
    return path.is_dir() and any(path.glob("*.db3")) and not any(path.glob("*.mcap"))


def read_sqlite_bag(path: Path, bag, topics: set[str] | None, raw_topics: set[str], raw_types: set[str]) -> None:
    """Fill `bag` (an arm_recording.bag_reader.Bag) from the sqlite3 bag at `path` (its directory or .db3)."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    folder = path.parent if path.is_file() else path
    with Reader(folder) as reader:
        bag.files = sorted(folder.glob("*.db3"))
        wanted = [c for c in reader.connections if _wanted(c, topics, raw_topics, raw_types)]
        for c in wanted:
            bag.topic_types.setdefault(c.topic, c.msgtype)
            (bag.raw if _is_raw(c, raw_topics, raw_types) else bag.messages).setdefault(c.topic, [])
        for connection, log_time, data in (reader.messages(connections=wanted) if wanted else ()):   # [] is all
            if _is_raw(connection, raw_topics, raw_types):
                bag.raw[connection.topic].append((log_time, bytes(data)))
                continue
            try:
                message = store.deserialize_cdr(data, connection.msgtype)
            except Exception as err:   # a type the store lacks, or bad CDR
                bag.undecodable[connection.topic] = bag.undecodable.get(connection.topic, 0) + 1
                bag.decode_errors.setdefault(connection.topic, f"{type(err).__name__}: {err}")
                continue
            bag.messages[connection.topic].append((log_time, message))


def _is_raw(connection, raw_topics: Iterable[str], raw_types: Iterable[str]) -> bool:
    return connection.topic in raw_topics or connection.msgtype in raw_types


def _wanted(connection, topics, raw_topics, raw_types) -> bool:
    return _is_raw(connection, raw_topics, raw_types) or topics is None or connection.topic in topics
