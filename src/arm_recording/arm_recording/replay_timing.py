"""Replay without ROS: each recorded topic's publisher QoS, and when each message of a recording is due.

A recording is paced by its own simulated clock, not by when the recorder received the messages (a lockstep
run is slower or faster than the wall clock): a message is due when the last /clock recorded before it (in
log order) is, at `rate` simulated seconds per wall second. A recording without /clock is paced by its log
time. The messages are paced as they are read, so a recording of any length is played in the memory of one
message. Used by `arm_recording.player` (the `arm play` command).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Iterator

import yaml

from arm_common import cdr

CLOCK_TOPIC = "/clock"
# rosbag2 writes the policies as words (Jazzy) or as their rmw enum values (older bags, other writers).
_RELIABILITY = {"reliable": "reliable", "best_effort": "best_effort", 1: "reliable", 2: "best_effort"}
_DURABILITY = {"transient_local": "transient_local", "volatile": "volatile", 1: "transient_local", 2: "volatile"}
_HISTORY = {"keep_last": "keep_last", "keep_all": "keep_all", 1: "keep_last", 2: "keep_all"}
DEFAULT_DEPTH = 10


@dataclass(frozen=True)
class PlaybackQos:
    reliability: str = "reliable"
    durability: str = "volatile"
    history: str = "keep_last"
    depth: int = DEFAULT_DEPTH


def offered_qos(profiles_yaml: str) -> PlaybackQos:
    """The publisher QoS of a recorded topic: its first offered profile's reliability, durability, history and
    depth (a latched topic stays transient-local, so a late reader still gets it); the defaults of a
    plain publisher for what the recording does not say."""
    try:
        profiles = yaml.safe_load(profiles_yaml) if profiles_yaml else None
    except yaml.YAMLError:
        profiles = None
    first = profiles[0] if isinstance(profiles, list) and profiles and isinstance(profiles[0], dict) else {}
    history = _HISTORY.get(first.get("history"), "keep_last")
    depth = first.get("depth")
    depth = depth if isinstance(depth, int) and depth > 0 else DEFAULT_DEPTH
    return PlaybackQos(_RELIABILITY.get(first.get("reliability"), "reliable"),
                       _DURABILITY.get(first.get("durability"), "volatile"), history, depth)


def paced(messages: Iterable[tuple[int, str, bytes]], rate: float,
          by_clock: bool) -> Iterator[tuple[float, str, bytes]]:
    """(due [s after the start], topic, data) of each (log_time_ns, topic, data) of `messages`, as they come, at
    `rate`: by the last /clock before it when `by_clock` (the recording has a /clock), else by its log time."""
    if not rate > 0.0:
        raise ValueError(f"rate = {rate} is invalid: allowed > 0")
    start = now = None
    for log_time, topic, data in messages:
        if not by_clock:
            start = log_time if start is None else start
            yield (log_time - start) * 1e-9 / rate, topic, data
            continue
        if topic == CLOCK_TOPIC:
            try:
                now = cdr.stamp_of(data)
            except ValueError:
                pass   # a malformed clock sample keeps the last time
            start = now if start is None else start
        yield (0.0 if now is None else (now - start) * 1e-9 / rate), topic, data
