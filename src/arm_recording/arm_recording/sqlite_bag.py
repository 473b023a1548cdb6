"""rosbag2's sqlite3 storage (`.db3`, rosbag2's default before Jazzy): how to tell one, and its QoS as YAML.

`arm_recording.bag_stream` reads it through rosbags, message by message, as it reads an MCAP's. A db3 bag has
no MCAP metadata records: what describes the run travels on its /arm/run_description topic
(arm_common.run_description).
"""
from __future__ import annotations

from pathlib import Path

import yaml


def is_sqlite_bag(path: Path) -> bool:
    """A `.db3` file, or a bag directory whose storage is sqlite3."""
    path = Path(path)
    if path.is_file():
        return path.suffix == ".db3"
    return path.is_dir() and any(path.glob("*.db3")) and not any(path.glob("*.mcap"))


def qos_yaml(profiles) -> str:
    """rosbags' Qos objects as an offered_qos_profiles YAML (the policies as their rmw enum values)."""
    return yaml.safe_dump([{"history": q.history.value, "depth": int(q.depth), "reliability": q.reliability.value,
                            "durability": q.durability.value} for q in profiles or []])
