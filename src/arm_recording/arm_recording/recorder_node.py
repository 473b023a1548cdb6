"""`recorder`: subscribes to every topic of the run with raw=True and writes a rosbag2-compatible MCAP.

It announces itself ready (`arm_common.readiness`) only once its reader of every recorded topic has matched
as many writers as the run's nodes declare, so that the simulator's step 0 waits for it.
The raw CDR bytes go to disk as received (no re-serialisation: rclpy pads some messages). The run's
scenario and resolved parameters (the file `run_info` names) are stored as an MCAP metadata record.
The recording ends when the simulator has reported the end of the run and every node of the run has left
the graph (then the queue is drained), or on SIGINT/SIGTERM (`arm_recording.end_of_run`); either way the file
is closed with its summary and `metadata.yaml`. Small chunks keep a SIGKILLed recording readable up to its
last chunk.
"""
from __future__ import annotations

import importlib
import json
import signal
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import HistoryPolicy, QoSProfile

from arm_common.node_runtime import RUN_QOS, RUN_QOS_DEPTH, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_common.readiness import unmatched
from arm_recording.bag_writer import BagWriter, qos_profiles_yaml
from arm_recording.end_of_run import EndOfRun
from arm_recording.parameters import RECORDER_PARAMETERS, RUN_TOPICS

OFFERED_QOS = qos_profiles_yaml(reliability="reliable", durability="transient_local", history="keep_last",
                                depth=RUN_QOS_DEPTH)
# Keep every sample until it is written: a recorder that falls behind must slow the writers, not drop data.
RECORD_QOS = QoSProfile(reliability=RUN_QOS.reliability, durability=RUN_QOS.durability,
                        history=HistoryPolicy.KEEP_ALL)


def message_class(type_name: str):
    """The rclpy class of ``pkg/msg/Name``."""
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


class RecorderNode(LockstepNode):
    def __init__(self, own_signals: bool = True, composed: bool = False, **node_options):
        super().__init__("recorder", **node_options)
        c = self.cfg = declare_parameters(self, RECORDER_PARAMETERS)
        if not c["bag"]:
            raise NodeStartError("recorder: parameter 'bag' = '' is invalid: allowed a bag directory path")
        self.writer = BagWriter(Path(c["bag"]), storage_chunk_size=c["chunk_size"])
        self.run_nodes: set[str] = set()
        if c["run_info"]:
            info = json.loads(Path(c["run_info"]).read_text())
            self.writer.add_metadata("arm_run", {k: json.dumps(v) for k, v in info.items()})
            self.run_nodes = set(info.get("nodes", {}))
        self.topics = [t for t in c["topics"].split(",") if t]
        self.readers = {}
        for topic in self.topics:
            self.writer.add_topic(topic, RUN_TOPICS[topic], OFFERED_QOS)
            self.readers[topic] = self.create_subscription(message_class(RUN_TOPICS[topic]), topic,
                                                           self._writer_for(topic), RECORD_QOS, raw=True)
        self.announced: dict[str, set[str]] = {}
        self.subscribe_ready(self.on_announced)
        self.ready_pending: float | None = None   # since when it waits to announce itself
        self.create_subscription(DiagnosticArray, "/diagnostics", self.on_diagnostics, RUN_QOS)
        # Composed in one process with the publishers: they stay until the recorder is done.
        self.end = EndOfRun(self.run_nodes, wait_for_publishers=not composed, now=time.monotonic())
        self.create_timer(0.05, self.on_poll)
        if own_signals:
            signal.signal(signal.SIGINT, self.on_signal)
            signal.signal(signal.SIGTERM, self.on_signal)

    def _writer_for(self, topic):
        def write(raw: bytes):
            now = time.time_ns()
            self.writer.write(topic, raw, now, now)
            self.end.last_message = time.monotonic()
        return write

    def on_diagnostics(self, msg: DiagnosticArray):
        for status in msg.status:
            self.end.on_status(status.name, [v.key for v in status.values])

    def on_signal(self, signum=None, frame=None):
        self.end.on_signal()

    @property
    def stop_requested(self) -> bool:
        return self.end.stop_requested

    def on_built(self) -> None:
        self.ready_pending = time.monotonic()

    def on_announced(self, name: str, topics: set[str]) -> None:
        self.announced[name] = topics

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
        if self.end.may_close(time.monotonic(), self.get_node_names,
                              lambda: any(self.count_publishers(t) > 0 for t in self.topics)):
            self.exit_code, self.done = self.end.exit_code, True

    def close(self, ack_timeout_s: float = 0.0):
        self.writer.close()
        counts = self.writer.topic_message_counts()
        self.get_logger().info(f"closed {self.cfg['bag']}: " + ", ".join(f"{t}={n}" for t, n in counts.items()))


main = main_for(RecorderNode, own_signals=True)
