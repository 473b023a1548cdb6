"""Start-up readiness: which nodes have all their endpoints, and whether every writer has matched its readers.

Each node, once built, announces on `/arm/ready` the topics it publishes and reads and, per topic, how many
readers its writers and how many writers its readers have matched (DDS matching: each side matches on its
own); it announces again whenever a count changes. The per-step topics are volatile (a late `ros2 topic
echo` gets the live stream, not a history), so a sample written before both sides have matched never
reaches that reader. Two rules close that gap:
- the recorder announces itself only when its reader of every recorded topic has matched as many writers as
  the run's announced nodes declare (`unmatched`);
- the simulator starts step 0 only when, for every announced node and for itself, every writer has matched
  as many readers, and every reader as many writers, as the announced nodes declare (`unmatched_endpoints`).
Lockstep nodes get a lost step again (the sim re-sends), the recorder never would. Nodes started one by one
(`ros2 run`) name no run: the sim then waits for whatever nodes announce themselves until they close the loop
(`open_inputs`: every topic one of them reads has a writer among them). No ROS here: the nodes call these
with what rclpy tells them.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

READY_TOPIC = "/arm/ready"
PUBLISHES_KEY = "publishes"
SUBSCRIBES_KEY = "subscribes"
MATCHED_KEY = "matched_readers"
MATCHED_WRITERS_KEY = "matched_writers"
MACHINERY = ("/rosout", "/parameter_events", READY_TOPIC)   # a ROS node's own topics, and this protocol's


@dataclass
class Announcement:
    """What a node said on /arm/ready. `matched` None: a node that does not report its matches."""
    publishes: set[str] = field(default_factory=set)
    subscribes: Counter = field(default_factory=Counter)   # topic -> the node's readers of it
    matched: dict[str, int] | None = None                  # topic it publishes -> readers its writers matched
    matched_writers: dict[str, int] | None = None          # topic it reads -> writers its readers matched


def publishes_value(topics: Iterable[str]) -> str:
    """The announcement's list of published topics (those of a ROS node's own machinery left out)."""
    return ",".join(sorted({t for t in topics if t not in MACHINERY}))


def parse_publishes(value: str) -> set[str]:
    return {t for t in value.split(",") if t}


def subscribes_value(topics: Iterable[str]) -> str:
    """The topics a node reads, once per reader (a topic read twice is listed twice)."""
    return ",".join(sorted(t for t in topics if t not in MACHINERY))


def parse_subscribes(value: str) -> Counter:
    return Counter(t for t in value.split(",") if t)


def matched_value(counts: Mapping[str, int]) -> str:
    return ",".join(f"{t}={n}" for t, n in sorted(counts.items()) if t not in MACHINERY)


def parse_matched(value: str) -> dict[str, int]:
    pairs = (item.rsplit("=", 1) for item in value.split(",") if "=" in item)
    return {t: int(n) for t, n in pairs if n.isdigit()}


def parse_announcement(values: Mapping[str, str]) -> Announcement:
    """An /arm/ready status's key-values; a node that sends no matched counts is not held to them."""
    matched, writers = values.get(MATCHED_KEY), values.get(MATCHED_WRITERS_KEY)
    return Announcement(parse_publishes(values.get(PUBLISHES_KEY, "")),
                        parse_subscribes(values.get(SUBSCRIBES_KEY, "")),
                        None if matched is None else parse_matched(matched),
                        None if writers is None else parse_matched(writers))


def unmatched_endpoints(announced: Mapping[str, Announcement], nodes: Iterable[str]) -> dict[str, str]:
    """What keeps step 0 from going, for the announced nodes of `nodes`: {"<node> <topic>": "<m> of <n>
    readers"} for a topic a node publishes whose writers have matched fewer readers than the nodes declare,
    and "<m> of <n> writers" for a topic it reads whose readers have matched fewer writers than the nodes
    declare (once per reader). Empty: every sample written from now on reaches every declared reader."""
    nodes = [n for n in nodes if n in announced]
    readers = sum((announced[n].subscribes for n in nodes), Counter())
    writers = expected_writers(announced, nodes)
    missing = {}
    for n in nodes:
        a = announced[n]
        for topic in sorted(a.publishes) if a.matched is not None else ():
            if (have := a.matched.get(topic, 0)) < readers[topic]:
                missing[f"{n} {topic}"] = f"{have} of {readers[topic]} readers"
        for topic, count in sorted(a.subscribes.items()) if a.matched_writers is not None else ():
            if (have := a.matched_writers.get(topic, 0)) < count * writers[topic]:
                missing[f"{n} {topic}"] = f"{have} of {count * writers[topic]} writers"
    return missing


def expected_writers(announced: Mapping[str, Announcement], nodes: Iterable[str]) -> Counter:
    """Per topic, how many writers the given nodes declared (a node absent from `announced` declares none)."""
    return Counter(t for n in nodes if n in announced for t in announced[n].publishes)


def unmatched(announced: Mapping[str, Announcement], nodes: Iterable[str], matched: Mapping[str, int]) -> dict:
    """What keeps the recorder from being ready: {node: 'not announced'} and {topic: (matched, expected)}
    for every recorded topic (the keys of `matched`) with fewer matched writers than declared. Empty: ready."""
    nodes = list(nodes)
    missing: dict = {n: "not announced" for n in nodes if n not in announced}
    want = expected_writers(announced, nodes)
    missing.update({t: (have, want[t]) for t, have in matched.items() if have < want[t]})
    return missing


def open_inputs(announced: Mapping[str, Announcement], observers: Iterable[str] = ()) -> dict[str, str]:
    """The loop's inputs that no announced node writes: {"<node> <topic>": "no writer announced"} for every
    topic an announced node reads and none declares it publishes. `observers` (the recorder: it reads every
    topic a run may have) are not held to it. Empty: the announced nodes close the loop."""
    written = expected_writers(announced, announced)
    skip = set(observers)
    return {f"{n} {topic}": "no writer announced" for n, a in sorted(announced.items()) if n not in skip
            for topic in sorted(a.subscribes) if written[topic] == 0}
