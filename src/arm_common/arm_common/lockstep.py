"""Pairing the inputs of one lockstep step by their stamp, and answering duplicates from a cache.

Every node of a step waits for a set of inputs carrying the same stamp (e.g. the state and the reference
of t_k). `StampJoin` collects them; when the set is complete it hands it over once. An input whose stamp
was already answered is a duplicate (the simulator re-sent a state): the node re-publishes its cached
answer instead of computing again, so integral states never advance twice. An input older than the
newest answered stamp is stale and is counted, never applied; a second copy of an input for a pending
step is counted and ignored (the first one received is used).
"""
from __future__ import annotations

from typing import Any, Callable

from arm_common.parameters import Counters

PENDING_LIMIT = 64


class StampJoin:
    def __init__(self, required: tuple[str, ...]):
        self.required = tuple(required)
        self._required = frozenset(required)
        self.pending: dict[int, dict[str, Any]] = {}   # by stamp, oldest first
        self.last_answered: int | None = None
        self.answer: Any = None
        self.counters = Counters()

    def add(self, name: str, stamp: int, value: Any) -> tuple[str, Any]:
        """('complete', inputs) | ('duplicate', cached answer) | ('stale', None) | ('waiting', None)."""
        if self.last_answered is not None and stamp <= self.last_answered:
            if stamp == self.last_answered:
                self.counters.add(f"duplicate_{name}")
                return "duplicate", self.answer
            self.counters.add(f"stale_{name}")
            return "stale", None
        inputs = self.pending.setdefault(stamp, {})
        if name in inputs:
            # The first message of an input for a step is the one used: a later copy is a duplicate.
            self.counters.add(f"duplicate_{name}")
            return "waiting", None
        inputs[name] = value
        if len(self.pending) > PENDING_LIMIT:
            del self.pending[next(iter(self.pending))]
            self.counters.add("dropped_incomplete")
        if self._required <= inputs.keys():
            # This step is done with, and so is every older one still pending: it can no longer be answered.
            if len(self.pending) == 1:
                self.pending.clear()
            else:
                for done in [s for s in self.pending if s <= stamp]:
                    del self.pending[done]
            return "complete", inputs
        return "waiting", None

    def answered(self, stamp: int, answer: Any) -> None:
        self.last_answered, self.answer = stamp, answer


class StepResponder:
    """The answering pattern of a controller node: pair a step's inputs, compute once, re-send on duplicates.

    `respond(stamp, inputs) -> message` computes the answer of a complete step; `publish(message)` sends it.
    A re-sent state (the simulator's retransmission) gets the cached answer again.
    """

    def __init__(self, required: tuple[str, ...], respond: Callable[[int, dict], Any],
                 publish: Callable[[Any], None], resend_on: str = "state"):
        self.join = StampJoin(required)
        self._respond, self._publish, self._resend_on = respond, publish, resend_on

    def offer(self, name: str, stamp: int, value: Any) -> None:
        status, got = self.join.add(name, stamp, value)
        if status == "duplicate" and name == self._resend_on:
            self._publish(got)
        elif status == "complete":
            answer = self._respond(stamp, got)
            self.join.answered(stamp, answer)
            self._publish(answer)
