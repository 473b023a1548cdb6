"""`recorder`: subscribes to every topic of the run with raw=True and writes a rosbag2-compatible MCAP.

It announces itself ready (`arm_common.readiness`) only once its reader of every recorded topic has matched
as many writers as the run's nodes declare, so that the simulator's step 0 waits for it.
The raw CDR bytes go to disk as received (no re-serialisation: rclpy pads some messages). The run's
scenario and resolved parameters (the file `run_info` names) are stored as an MCAP metadata record.
The recording ends when the simulator has reported the end of the run and every node of the run has left
the graph (then the queue is drained), or on SIGINT/SIGTERM (`arm_recording.end_of_run`); either way the file
is closed with its summary and `metadata.yaml`. The end of the run is read from the /diagnostics messages it
records (one reader per topic): the run has ended for the recorder exactly when the sim's final status is in
the bag. Small chunks keep a SIGKILLed recording readable up to its
last chunk.
A write that fails (a full disk) ends the recording at once, the file cut at its last complete chunk
(`BagWriter.abandon`), and the exit code is 5. Messages DDS reports lost to a reader (a recorder stalled for
longer than the writers' history) are logged, stored in the metadata record `arm_recording_lost`, and give
exit 5 too.
"""
from __future__ import annotations

import importlib
import json
import signal
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.serialization import deserialize_message

from arm_common.errors import EXIT_RECORDING, describe_os_error
from arm_common.node_runtime import LockstepNode, NodeStartError, declare_parameters, main_for, qos_for
from arm_common.readiness import Announcement, unmatched
from arm_recording.bag_writer import LOST_RECORD, BagWriter, qos_profiles_yaml
from arm_recording.end_of_run import EndOfRun
from arm_recording.parameters import RECORDER_PARAMETERS, RUN_TOPICS

STATUS_TOPIC = "/diagnostics"   # the sim's final status there ends the run


def offered_qos(topic: str) -> str:
    """`offered_qos_profiles` of a recorded topic: what the run's writers of it offer."""
    q = qos_for(topic)
    return qos_profiles_yaml(reliability=q.reliability.name.lower(), durability=q.durability.name.lower(),
                             history=q.history.name.lower(), depth=q.depth)


def record_qos(topic: str) -> QoSProfile:
    """The writers' reliability and durability; every sample kept until it is written: a recorder that
    falls behind must slow the writers, not drop data."""
    q = qos_for(topic)
    return QoSProfile(reliability=q.reliability, durability=q.durability, history=HistoryPolicy.KEEP_ALL)


def message_class(type_name: str):
    """The rclpy class of ``pkg/msg/Name``."""
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


class RecorderNode(LockstepNode):
    background_reader = True   # in a container: it records what the loop sent, after the loop has it

    def __init__(self, own_signals: bool = True, composed: bool = False, **node_options):
        super().__init__("recorder", **node_options)
        c = self.cfg = declare_parameters(self, RECORDER_PARAMETERS)
        if not c["bag"]:
            raise NodeStartError("recorder: parameter 'bag' = '' is invalid: allowed a bag directory path")
        self.failed = False            # a write failed (the disk is full): the recording is over, exit 5
        self.lost: dict[str, int] = {}  # messages DDS reported lost to this reader, per topic (exit 5)
        self.bag_closed = False
        info = json.loads(Path(c["run_info"]).read_text()) if c["run_info"] else {}
        self.run_nodes = set(info.get("nodes", {}))
        self.topics = [t for t in c["topics"].split(",") if t]
        try:
            self.writer = BagWriter(Path(c["bag"]), storage_chunk_size=c["chunk_size"])
            if info:
                self.writer.add_metadata("arm_run", {k: json.dumps(v) for k, v in info.items()})
            for topic in self.topics:
                self.writer.add_topic(topic, RUN_TOPICS[topic], offered_qos(topic))
        except OSError as err:
            raise NodeStartError(f"recorder: cannot write the bag {c['bag']}: {describe_os_error(err)}",
                                 EXIT_RECORDING) from err
        self.readers = {}
        # /diagnostics is read even when it is not recorded: the run's end comes on it.
        subscribed = self.topics if STATUS_TOPIC in self.topics else [*self.topics, STATUS_TOPIC]
        for topic in subscribed:
            self.readers[topic] = self.create_subscription(
                message_class(RUN_TOPICS[topic]), topic, self._writer_for(topic), record_qos(topic), raw=True,
                event_callbacks=SubscriptionEventCallbacks(message_lost=self._loss_counter(topic)))
        self.announced: dict[str, Announcement] = {}
        self.subscribe_ready(self.on_announced)
        self.ready_pending: float | None = None   # since when it waits to announce itself
        # Composed in one process with the publishers: they stay until the recorder is done.
        self.end = EndOfRun(self.run_nodes, wait_for_publishers=not composed, now=time.monotonic())
        self.create_timer(0.05, self.on_poll)
        if own_signals:
            signal.signal(signal.SIGINT, self.on_signal)
            signal.signal(signal.SIGTERM, self.on_signal)

    def _writer_for(self, topic):
        recorded = topic in self.topics

        def write(raw: bytes):
            if topic == STATUS_TOPIC:
                self.on_status(raw)
            if self.failed or not recorded:
                return
            now = time.time_ns()
            try:
                self.writer.write(topic, raw, now, now)
            except OSError as err:
                self.recording_failed(err)
                return
            self.end.last_message = time.monotonic()
        return write

    def _loss_counter(self, topic):
        def on_lost(status) -> None:
            # The run's writers keep the last RUN_QOS_DEPTH samples (node_runtime): a reader stalled longer
            # (the recorder stopped, or starved of CPU) loses the older ones, and DDS says so here.
            self.lost[topic] = int(status.total_count)
            self.get_logger().error(f"lost {status.total_count} {topic} messages: the recording has a gap",
                                    throttle_duration_sec=1.0)
        return on_lost

    def recording_failed(self, err: OSError) -> None:
        """A write failed: end the recording here, with the bag readable up to its last complete chunk."""
        self.failed = True
        described = self.writer.abandon()
        bag = self.cfg["bag"]
        self.get_logger().error(
            f"recording stopped: {err.strerror or err} while writing {bag}; the bag keeps every chunk written "
            f"before (arm analyze reads it{'' if described else '; its metadata.yaml could not be updated'}); "
            f"free space, then `arm reindex {bag}` makes it complete")
        self.exit_code, self.done = EXIT_RECORDING, True

    def on_status(self, raw: bytes) -> None:
        try:
            msg = deserialize_message(raw, DiagnosticArray)
        except Exception:   # any other participant may publish on /diagnostics: not the sim's, then
            return
        for status in msg.status:
            self.end.on_status(status.name, [v.key for v in status.values])

    def on_signal(self, signum=None, frame=None):
        self.end.on_signal(time.monotonic())

    @property
    def stop_requested(self) -> bool:
        return self.end.stop_requested

    def on_built(self) -> None:
        self.ready_pending = time.monotonic()

    def on_announced(self, name: str, announcement: Announcement) -> None:
        self.announced[name] = announcement

    def announce_when_matched(self) -> None:
        matched = {t: r.get_publisher_count() for t, r in self.readers.items()}
        missing = unmatched(self.announced, sorted(self.run_nodes - {self.get_name()}), matched)
        if missing:
            if time.monotonic() - self.ready_pending > 5.0:
                self.get_logger().warning(f"not ready yet, waiting for: {missing}", throttle_duration_sec=5.0)
            return
        self.ready_pending = None
        self.announce_ready()
        self.get_logger().info("ready: writers matched " + ", ".join(f"{t}={n}" for t, n in matched.items() if n))

    def on_poll(self):
        if self.ready_pending is not None:
            self.announce_when_matched()
        if not self.failed and self.end.may_close(time.monotonic(), self.get_node_names,
                                                  lambda: any(self.count_publishers(t) > 0 for t in self.topics)):
            if self.close_bag():
                # Stopped by a signal after the run's end (as the launcher does), a gap is still a fault.
                self.exit_code = EXIT_RECORDING if self.lost and self.end.run_ended else self.end.exit_code
                self.done = True

    def close_bag(self) -> bool:
        """Close the bag with its summary; False when the disk failed on the way (then exit 5, as for a write).
        Messages lost on the way are said in a metadata record `arm_recording_lost`, and the exit code is 5."""
        if self.bag_closed:
            return True
        try:
            if self.lost:
                self.writer.add_metadata(LOST_RECORD, {t: str(n) for t, n in self.lost.items()})
            self.writer.close()
            self.bag_closed = True
        except OSError as err:
            self.recording_failed(err)
            return False
        counts = self.writer.topic_message_counts()
        self.get_logger().info(f"closed {self.cfg['bag']}: " + ", ".join(f"{t}={n}" for t, n in counts.items()))
        return True

    def close(self, ack_timeout_s: float = 0.0):
        if not self.failed:   # stopped otherwise than by its own end of run (rclpy shut down, a container)
            self.close_bag()


main = main_for(RecorderNode, own_signals=True)
