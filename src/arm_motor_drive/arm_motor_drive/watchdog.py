"""The current driver's watchdog, without ROS: which step has waited too long for its inputs, and the latch.

The clock starts at the oldest state not yet answered: a newer state (in real time the sim ticks on while a
node is silent) does not restart it, and a re-sent one keeps it. It is armed by the first answered step:
before it, a silent input is DDS still matching, not a fault. When the oldest unanswered state is
`timeout_s` old, the watchdog fires for the newest state's step (in lockstep the same one; in real time the
one the sim is on). The inputs that step still lacks are the silent ones, named by the nodes that publish
them. The fault latches: from then on every new state is answered at once with the flagged safe command.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable


class Watchdog:
    def __init__(self, timeout_s: float):
        self.timeout_s = timeout_s
        self.waiting: tuple[int, float] | None = None   # the oldest unanswered state: (stamp, arrival time)
        self.latest: tuple[int, float] | None = None    # the newest state seen
        self.tripped: list[str] | None = None           # once fired: the silent nodes (or inputs)

    def state_arrived(self, stamp: int, now: float, last_answered: int | None) -> bool:
        """A state arrived (`last_answered`: the newest answered stamp). True: the fault is latched and this
        fresh state must get the safe command at once."""
        if last_answered is not None and stamp <= last_answered:
            return False                                # a re-sent or old state: answered from the cache
        if self.latest is None or stamp > self.latest[0]:
            self.latest = (stamp, now)
        if self.waiting is None:                        # a re-sent state keeps its clock
            self.waiting = self.latest
        return self.tripped is not None

    def answered(self, stamp: int) -> None:
        """The step of `stamp` was answered: a newer state already waiting keeps its arrival time."""
        if self.waiting is not None and stamp >= self.waiting[0]:
            self.waiting = self.latest if self.latest[0] > stamp else None

    def due(self, now: float, last_answered: int | None) -> int | None:
        """The stamp of the step to answer with the safe command now, or None (not armed, answered, not
        yet `timeout_s`, or already fired)."""
        if self.waiting is None or last_answered is None:
            return None
        oldest, since = self.waiting
        if last_answered >= oldest:
            self.waiting = None
            return None
        if self.tripped is not None or now - since < self.timeout_s:
            return None
        return self.latest[0]

    def trip(self, stamp: int, required: Iterable[str], have: Iterable[str],
             publishers_of: Callable[[str], Iterable[str]]) -> str:
        """Fire for the step of `stamp`, whose inputs received so far are `have`; `publishers_of(input)`
        names the nodes publishing an input. Latches, and returns the text to log and report."""
        have = set(have)
        silent = [name for name in required if name not in have]
        self.tripped = sorted({node for name in silent for node in publishers_of(name)}) or silent
        text = (f"watchdog: no {', '.join(silent)} for t={self.waiting[0] * 1e-9:.6f} s within {self.timeout_s} s "
                f"(silent: {', '.join(self.tripped)}); safe command sent from t={stamp * 1e-9:.6f} s")
        self.waiting = None
        return text
