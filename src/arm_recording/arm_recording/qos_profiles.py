"""A topic's ``offered_qos_profiles`` as rosbag2 (metadata version 9) stores them, without rclpy.

rosbag2 stores the QoS profiles a topic's writers offered twice: as a YAML string in the MCAP channel's
metadata, and as the list that string encodes in ``metadata.yaml``. rosbags silently yields no messages of a
topic whose two copies differ, so both are made here from one list of profiles. A profile's policies are the
words of rosbag2's ``rmw_qos_*_policy_to_str``; a duration is {sec, nsec}, rmw's RMW_DURATION_INFINITE for
"none" (no deadline, lifespan or lease).
"""
from __future__ import annotations

from typing import Any, Iterable, Mapping

import yaml

from arm_recording import metadata_yaml

NS_PER_S = 1_000_000_000
INFINITE_NS = 2**63 - 1   # what an rclpy Duration of RMW_DURATION_INFINITE holds
INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}

# The rmw enum values of each policy, with the names rosbag2 writes.
HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
RELIABILITY = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available"}
DURABILITY = {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown", 4: "best_available"}
LIVELINESS = {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown", 5: "best_available"}


def policy(value: Any, names: Mapping[int, str], what: str) -> str:
    """A policy's name from a name ("reliable", any case), an rmw enum value, or an enum (its ``.name``)."""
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


def duration(ns: int | None) -> dict[str, int]:
    """{sec, nsec} of `ns` nanoseconds; None, or rclpy's infinite duration, is INFINITE_DURATION."""
    if ns is None or ns >= INFINITE_NS:
        return dict(INFINITE_DURATION)
    if ns < 0:
        raise ValueError(f"negative QoS duration {ns} ns")
    sec, nsec = divmod(int(ns), NS_PER_S)
    return {"sec": sec, "nsec": nsec}


def qos_profile(reliability: Any = "reliable", durability: Any = "volatile",
                history: Any = "keep_last", depth: int = 10, *,
                deadline_ns: int | None = None, lifespan_ns: int | None = None,
                liveliness: Any = "automatic", liveliness_lease_duration_ns: int | None = None,
                avoid_ros_namespace_conventions: bool = False) -> dict[str, Any]:
    """One QoS profile as rosbag2 stores it, its keys in rosbag2's order; durations in ns, None = infinite."""
    return {
        "history": policy(history, HISTORY, "history"),
        "depth": int(depth),
        "reliability": policy(reliability, RELIABILITY, "reliability"),
        "durability": policy(durability, DURABILITY, "durability"),
        "deadline": duration(deadline_ns),
        "lifespan": duration(lifespan_ns),
        "liveliness": policy(liveliness, LIVELINESS, "liveliness"),
        "liveliness_lease_duration": duration(liveliness_lease_duration_ns),
        "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions),
    }


def qos_profile_from_rclpy(profile: Any) -> dict[str, Any]:
    """An ``rclpy.qos.QoSProfile`` (e.g. from ``get_publishers_info_by_topic``) as rosbag2 stores it.

    Duck-typed, so this module never imports rclpy. ``ros2 bag record`` stores exactly these discovered
    profiles (history ``unknown`` and depth 0: discovery does not carry them).
    """
    return qos_profile(
        profile.reliability, profile.durability, profile.history, profile.depth,
        deadline_ns=profile.deadline.nanoseconds, lifespan_ns=profile.lifespan.nanoseconds,
        liveliness=profile.liveliness,
        liveliness_lease_duration_ns=profile.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def dump_qos_profiles(profiles: Iterable[Mapping[str, Any]]) -> str:
    """The ``offered_qos_profiles`` string of a list of profiles (yaml-cpp's layout; ``[]`` for none)."""
    profiles = list(profiles)
    return metadata_yaml.dump(profiles) if profiles else "[]"


def qos_profiles_yaml(reliability: Any = "reliable", durability: Any = "volatile",
                      history: Any = "keep_last", depth: int = 10, **more: Any) -> str:
    """The ``offered_qos_profiles`` string of one profile (:func:`qos_profile`'s arguments)."""
    return dump_qos_profiles([qos_profile(reliability, durability, history, depth, **more)])


def parse_offered_qos(text: str) -> list[dict[str, Any]]:
    """The list of profiles an ``offered_qos_profiles`` string encodes ("" is none); ValueError when it is not
    a YAML list of mappings, or holds values metadata.yaml cannot carry as they are."""
    try:
        profiles = yaml.safe_load(text) if text else []
    except yaml.YAMLError as err:
        raise ValueError(f"offered_qos_profiles is not YAML: {err}") from None
    if profiles is None:
        profiles = []
    if not isinstance(profiles, list) or not all(isinstance(p, dict) for p in profiles):
        raise ValueError("offered_qos_profiles must be a YAML list of mappings "
                         "(metadata version 9); build it with qos_profiles_yaml()")
    # What metadata.yaml gets must read back as exactly this list.
    try:
        carried = yaml.safe_load(metadata_yaml.dump({"q": profiles}))["q"] == profiles
    except TypeError:   # a value the emitter cannot write (a float, a date)
        carried = False
    if not carried:
        raise ValueError(f"offered_qos_profiles has values metadata.yaml cannot carry: {text!r}")
    return profiles
