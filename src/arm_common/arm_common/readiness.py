"""Start-up readiness: which nodes have all their endpoints, and whether the recorder has matched their writers.

Each node, once built, announces on `/arm/ready` the topics it publishes. The recorder announces itself only
when its reader of every recorded topic has matched as many writers as the run's announced nodes declare:
a reader that matches after the first samples can lose them (Fast DDS drops transient-local history for some
late-joining readers, eProsima/Fast-DDS#3822), and the recorder, unlike the lockstep nodes, never gets them
again. The simulator waits for every node's announcement, the recorder's included, before step 0.
No ROS here: the nodes call these with what rclpy tells them.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping

READY_TOPIC = "/arm/ready"
PUBLISHES_KEY = "publishes"


def publishes_value(topics: Iterable[str]) -> str:
    """The announcement's list of published topics (those of a ROS node's own machinery left out)."""
    return ",".join(sorted({t for t in topics if t not in ("/rosout", "/parameter_events", READY_TOPIC)}))


def parse_publishes(value: str) -> set[str]:
    return {t for t in value.split(",") if t}


def expected_writers(announced: Mapping[str, set[str]], nodes: Iterable[str]) -> Counter:
    """Per topic, how many writers the given nodes declared (a node absent from `announced` declares none)."""
    return Counter(t for n in nodes for t in announced.get(n, ()))


def unmatched(announced: Mapping[str, set[str]], nodes: Iterable[str], matched: Mapping[str, int]) -> dict:
    """What keeps the recorder from being ready: {node: 'not announced'} and {topic: (matched, expected)}
    for every recorded topic (the keys of `matched`) with fewer matched writers than declared. Empty: ready."""
    nodes = list(nodes)
    missing: dict = {n: "not announced" for n in nodes if n not in announced}
    want = expected_writers(announced, nodes)
    missing.update({t: (have, want[t]) for t, have in matched.items() if have < want[t]})
    return missing
