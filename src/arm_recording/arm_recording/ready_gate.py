"""When the recorder may announce itself ready, without ROS.

The per-step topics are volatile: a sample written before the recorder's reader has matched its writer never
reaches the bag. So the recorder announces itself on /arm/ready (which the sim's step 0 waits for) only once
every node of the run has announced itself and its reader of every recorded topic has matched as many
writers as those nodes declare (`arm_common.readiness.unmatched`). It says what it still waits for after
WARN_AFTER_S.
"""
from __future__ import annotations

from typing import Iterable, Mapping

from arm_common.readiness import Announcement, unmatched

WARN_AFTER_S = 5.0


class ReadyGate:
    """The announcements of the run's nodes (`nodes`: every one but the recorder), and since when it waits."""

    def __init__(self, nodes: Iterable[str]):
        self.nodes = sorted(nodes)
        self.announced: dict[str, Announcement] = {}
        self.waiting_since: float | None = None   # None: not built yet, or announced already

    def on_announced(self, name: str, announcement: Announcement) -> None:
        self.announced[name] = announcement

    def start(self, now: float) -> None:
        """The recorder is built: from now on it waits to announce itself."""
        self.waiting_since = now

    @property
    def waiting(self) -> bool:
        return self.waiting_since is not None

    def missing(self, matched: Mapping[str, int]) -> dict:
        """What it still waits for, given each read topic's matched writers ({}: ready, and it stops waiting)."""
        missing = unmatched(self.announced, self.nodes, matched)
        if not missing:
            self.waiting_since = None
        return missing

    def overdue(self, now: float) -> bool:
        """Whether it has waited long enough to say what for."""
        return self.waiting and now - self.waiting_since > WARN_AFTER_S


def ready_line(matched: Mapping[str, int]) -> str:
    """The log line of the announcement: the topics whose reader has matched writers, with their counts."""
    return "ready: writers matched " + ", ".join(f"{t}={n}" for t, n in matched.items() if n)
