"""When `arm play` may start: once its writers have matched the readers that were already there. No ROS here.

The per-step topics are volatile, so a sample written before a reader has matched its writer never reaches
that reader: a recording played at once reaches a `ros2 topic echo` started before it only in part, or not
at all (a new participant learns of an older one at the older one's next announcement, up to the announcement
period later, and endpoints match some 0.2 s after that). The player therefore waits at least DISCOVERY_S
to learn of the readers in the graph: Fast DDS's default announcement period, 3 s, which a `ros2 topic echo`
has (ours is 0.5 s: arm_common.dds_profile), the matching and a margin; measured, a reader with the default
profile was not yet in the graph 1 s after the player started in 7 plays of 20. Then it waits until every
writer has matched as many readers as the graph holds on its topic, `timeout_s` at most.
"""
from __future__ import annotations

from collections.abc import Mapping

DISCOVERY_S = 3.5   # the graph's readers are known by then (a reader with Fast DDS's defaults: 0 … 3.2 s)
TIMEOUT_S = 10.0    # the default longest wait


def unmatched(readers: Mapping[str, int], matched: Mapping[str, int]) -> dict[str, tuple[int, int]]:
    """{topic: (matched, readers in the graph)} for every topic whose writer has matched fewer readers than
    the graph shows on it ({}: every reader there is matched)."""
    return {t: (matched.get(t, 0), n) for t, n in sorted(readers.items()) if matched.get(t, 0) < n}


def may_start(elapsed_s: float, readers: Mapping[str, int], matched: Mapping[str, int],
              timeout_s: float = TIMEOUT_S) -> bool:
    """Whether playback starts now, `elapsed_s` after the writers were made: the graph has had DISCOVERY_S
    (capped by `timeout_s`) to show its readers and all are matched, or `timeout_s` has passed."""
    if elapsed_s >= timeout_s:
        return True
    return elapsed_s >= min(DISCOVERY_S, timeout_s) and not unmatched(readers, matched)


def summary(readers: Mapping[str, int], matched: Mapping[str, int], elapsed_s: float) -> str:
    """The line that says what the player found before it started."""
    late = unmatched(readers, matched)
    if late:
        waiting = ", ".join(f"{t} ({m} of {n})" for t, (m, n) in late.items())
        return f"after {elapsed_s:.1f} s, readers not matched yet: {waiting}; playing now"
    found = {t: n for t, n in sorted(readers.items()) if n}
    if not found:
        return f"no reader found within {elapsed_s:.1f} s; playing to whoever joins"
    total = sum(found.values())
    return (f"matched {total} reader{'s' * (total != 1)} on {len(found)} topic{'s' * (len(found) != 1)} in "
            f"{elapsed_s:.1f} s: " + ", ".join(f"{t} ({n})" for t, n in found.items()))
