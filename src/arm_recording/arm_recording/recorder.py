"""The recorder without ROS: one run's bag, what it writes, what DDS lost, when it closes and its exit code.

`recorder_node` hands it every message its raw readers take and what DDS tells them; it decides the rest:
- each message of a recorded topic goes to the bag as received, stamped with the wall time [ns] it arrived
  (rosbag2's log time); /diagnostics is read even when it is not recorded, since the sim's final status
  on it ends the run (`arm_recording.end_of_run`);
- a write that fails (a full disk) ends the recording at once: the bag is cut at its last complete chunk
  (`BagWriter.abandon`), nothing more is written, and the exit code is 5;
- messages DDS reports lost to a reader (a recorder stalled for longer than the writers' history) are
  stored in the metadata record `arm_recording_lost` when the bag closes, and give exit code 5 too;
- the bag closes with its summary and metadata.yaml once `EndOfRun` says so (or the node is closed);
- with `max_bag_size` [bytes] or `max_bag_duration` [s], the bag is split into numbered files as rosbag2 splits
  it (`BagWriter`), which also bounds the writer's memory (a file's summary grows with the file);
- a recorder given no bag writes bags/rosbag2_<local time>, as `ros2 bag record` does (`default_bag`).
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Callable, Iterable

from arm_common import strict_json
from arm_common.errors import EXIT_RECORDING
from arm_common.paths import bags_dir
from arm_recording.bag_writer import LOST_RECORD, BagWriter
from arm_recording.end_of_run import EndOfRun
from arm_recording.parameters import RUN_TOPICS

STATUS_TOPIC = "/diagnostics"   # the sim's final status there ends the run
RUN_RECORD = "arm_run"          # metadata record: the run's scenario and nodes, each value as JSON


def read_run_info(path: str) -> dict:
    """The run's description the launcher wrote (JSON), {} when there is none (a recorder started alone)."""
    return strict_json.loads(Path(path).read_text()) if path else {}


def default_bag(now: float | None = None) -> Path:
    """Where a recorder given no bag writes: bags/rosbag2_YYYY_MM_DD-HH_MM_SS (local time `now`, [s] since the
    epoch), the name `ros2 bag record` gives."""
    return bags_dir() / time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S", time.localtime(now))


def recorded_topics(topics: str) -> list[str]:
    """The topics of the `topics` parameter (comma-separated), in its order."""
    return [t for t in topics.split(",") if t]


class Recorder:
    """One recording (module docstring).

    `offered_qos(topic)` is the ``offered_qos_profiles`` string of a recorded topic; `log` has ``info`` and
    ``error`` (the node's logger); `on_failed()` is called once a write or the closing failed. `composed`:
    the recorder shares its process with the run's nodes, so it does not wait for them to leave the graph.
    `split` holds `max_bag_size` and `max_bag_duration` (BagWriter's). An OSError from the constructor means the
    bag cannot be written at all.
    """

    def __init__(self, bag: str, topics: str, run_info: dict, chunk_size: int, offered_qos: Callable[[str], str],
                 composed: bool, log, on_failed: Callable[[], None], wall_ns: Callable[[], int] = time.time_ns,
                 monotonic: Callable[[], float] = time.monotonic, split: dict | None = None):
        self.bag, self.log, self.on_failed = bag, log, on_failed   # the bag as the parameter names it
        self.wall_ns, self.monotonic = wall_ns, monotonic
        self.topics = recorded_topics(topics)
        self.run_nodes = set(run_info.get("nodes", {}))
        self.failed = False             # a write failed: the recording is over
        self.lost: dict[str, int] = {}  # messages DDS reported lost to a reader, per topic
        self.closed = False
        self.writer = BagWriter(Path(bag), storage_chunk_size=chunk_size, **(split or {}))
        if run_info:
            self.writer.add_metadata(RUN_RECORD, {k: strict_json.dumps(v) for k, v in run_info.items()})
        for topic in self.topics:
            self.writer.add_topic(topic, RUN_TOPICS[topic], offered_qos(topic))
        self.end = EndOfRun(self.run_nodes, wait_for_publishers=not composed, now=monotonic())

    @property
    def subscribed(self) -> list[str]:
        """The topics to read: the recorded ones, and /diagnostics."""
        return self.topics if STATUS_TOPIC in self.topics else [*self.topics, STATUS_TOPIC]

    def on_status(self, name: str, keys: Iterable[str]) -> None:
        """A status of a /diagnostics message (its name and its values' keys)."""
        self.end.on_status(name, keys)

    def record(self, topic: str, raw: bytes) -> None:
        """A message as its reader took it (CDR bytes); written when its topic is recorded."""
        if self.failed or topic not in self.topics:
            return
        now = self.wall_ns()
        try:
            self.writer.write(topic, raw, now, now)
        except OSError as err:
            self.fail(err)
            return
        self.end.last_message = self.monotonic()

    def on_lost(self, topic: str, total_count: int) -> None:
        """DDS says a reader has lost `total_count` messages of `topic` so far."""
        self.lost[topic] = int(total_count)

    def fail(self, err: OSError) -> None:
        """A write failed: end the recording here, with the bag readable up to its last complete chunk."""
        self.failed = True
        described = self.writer.abandon()
        self.log.error(
            f"recording stopped: {err.strerror or err} while writing {self.bag}; the bag keeps every chunk written "
            f"before (arm analyze reads it{'' if described else '; its metadata.yaml could not be updated'}); "
            f"free space, then `arm reindex {self.bag}` makes it complete")
        self.on_failed()

    def may_close(self, graph_nodes: Callable[[], Iterable[str]], any_publisher: Callable[[], bool]) -> bool:
        """Whether the bag may close now (`EndOfRun.may_close`); never after a failed write."""
        return not self.failed and self.end.may_close(self.monotonic(), graph_nodes, any_publisher)

    def close(self) -> bool:
        """Close the bag with its summary (and the lost messages' record); False when the disk failed on the way
        (then as for a failed write). Closing again does nothing."""
        if self.closed:
            return True
        try:
            if self.lost:
                self.writer.add_metadata(LOST_RECORD, {t: str(n) for t, n in self.lost.items()})
            self.writer.close()
            self.closed = True
        except OSError as err:
            self.fail(err)
            return False
        counts = self.writer.topic_message_counts()
        self.log.info(f"closed {self.bag}: " + ", ".join(f"{t}={n}" for t, n in counts.items()))
        return True

    @property
    def exit_code(self) -> int:
        """Once closed by its end of run: 5 when messages were lost in a run that ended (also when a signal
        stopped the recorder after the end, as the launcher does), else EndOfRun's (0, or 130)."""
        return EXIT_RECORDING if self.lost and self.end.run_ended else self.end.exit_code
