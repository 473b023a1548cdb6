"""A recording as consecutive stretches of simulated time, read in one pass: the analysis of a long run in memory
that does not grow with its length.

    for part in chunks("bags/long_...", chunk_s=60.0):   # Recordings of [0, 60), [60, 120), ... s
        part.joint_states.t                            # the steps stamped in that stretch only
    # the last one holds every status and the truncation, as the recording's end does

Each per-step message goes to the stretch k = ⌊stamp / chunk_s⌋ its header stamp falls in. A stretch is handed
on once a /joint_states message stamped `MARGIN_S` past its end has arrived (the loop's messages of one step
are logged within milliseconds of each other, so nothing of it comes later but re-sent copies, which the loader
drops anyway: a copy of a stretch already handed on is left out and counted in `late`). The memory is that of
about one stretch (`chunk_s` of every per-step topic) and of the decoded topics (statuses, design, description:
a few a second). A recording of one stretch is read whole, as `arm_analysis.load` reads it, message for message;
one without any per-step message is one stretch, empty.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterator

from arm_analysis.recording import DECODED, PER_STEP, Recording, recording_of
from arm_common.cdr import stamp_of
from arm_recording import cdr_arrays
from arm_recording.bag_reader import Bag, Decoding
from arm_recording.bag_stream import BagStream

STATES = "/joint_states"
MARGIN_S = 1.0    # [s] of simulated time past a stretch's end before it is handed on


class Chunked:
    """The pass over one recording; iterate it once. `late` counts the per-step copies left out; `more` says,
    once a stretch has been handed on, whether the recording goes on past it (known without reading further)."""

    def __init__(self, path, chunk_s: float):
        if not chunk_s > 0:
            raise ValueError(f"chunk_s = {chunk_s} is invalid: allowed > 0 s")
        self.path, self.chunk_ns, self.margin_ns = Path(path), round(chunk_s * 1e9), round(MARGIN_S * 1e9)
        self.late = 0
        self.more = False

    def __iter__(self) -> Iterator[Recording]:
        stream = BagStream(self.path, lambda t: t.name in DECODED or t.type in PER_STEP)
        decoded = Bag(path=self.path, files=stream.files, bag_metadata=stream.info)
        decoding = Decoding(decoded, stream)
        pending: dict[int, dict[str, list]] = {}   # stretch -> topic -> [(log time, CDR)]
        done = -1                                  # the last stretch handed on
        per_step: dict[str, bool] = {}
        for log_time, topic, data in stream:
            if topic not in per_step:
                per_step[topic] = stream.topics_seen[topic].type in PER_STEP
            if not per_step[topic]:
                decoding.message(log_time, topic, data)
                continue
            stamp = stamp_of(data) if len(data) >= cdr_arrays.STAMPED_MIN_BYTES else (done + 1) * self.chunk_ns
            k = stamp // self.chunk_ns
            if k <= done:
                self.late += 1
                continue
            pending.setdefault(k, {}).setdefault(topic, []).append((log_time, data))
            while topic == STATES and pending and (min(pending) + 1) * self.chunk_ns + self.margin_ns <= stamp:
                done = min(pending)
                self.more = True
                yield self._part(stream, decoded, pending.pop(done))
        if done < 0 and not pending:   # no step at all: one stretch, empty, which says what the recording holds
            pending[0] = {}
        for k in sorted(pending):
            part = self._part(stream, decoded, pending.pop(k))
            self.more = bool(pending)
            yield part

    def _part(self, stream: BagStream, decoded: Bag, raw: dict) -> Recording:
        """One stretch as a Recording, with what the decoded topics and the records held so far; its per-step
        topics in the order read_bag gives them (those with messages as they came, then the others, empty)."""
        bag = Bag(path=self.path, files=stream.files, messages=decoded.messages,
                  topic_types={t: r.type for t, r in stream.topics_seen.items()}, metadata=stream.metadata,
                  bag_metadata=stream.info, truncated=bool(stream.truncation_reason),
                  truncation_reason=stream.truncation_reason, raw=dict(raw))
        for name, topic in stream.topics_seen.items():
            if topic.type in PER_STEP and stream.selected(name):
                bag.raw.setdefault(name, [])
        return recording_of(self.path, bag)


def chunks(path, chunk_s: float = 60.0) -> Iterator[Recording]:
    """The Recordings of consecutive `chunk_s` [s] stretches of the recording at `path` (module docstring)."""
    return iter(Chunked(path, chunk_s))


def first_stretch(path, chunk_s: float = 60.0) -> tuple[Recording, bool]:
    """(the first `chunk_s` of the recording, whether it goes on past it); the recording is read that far only."""
    passing = Chunked(path, chunk_s)
    parts = iter(passing)
    first = next(parts)
    parts.close()
    return first, passing.more
