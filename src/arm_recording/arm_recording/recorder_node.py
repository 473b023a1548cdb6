"""`recorder`: subscribes to every topic of the run with raw=True and writes a rosbag2-compatible MCAP.

The rclpy side of `arm_recording.recorder` (what is written, lost, when it closes, the exit code): raw
readers of every recorded topic, with each topic's reliability and durability and KEEP_ALL history, their
DDS message-lost events, the /diagnostics statuses, the stop signals and a poll every POLL_S. The raw CDR
bytes go to disk as received (no re-serialisation: rclpy pads some messages). It announces itself ready
(`arm_recording.ready_gate`) only once its reader of every recorded topic has matched as many writers as the
run's nodes declare, so that the simulator's step 0 waits for it.
"""
from __future__ import annotations

import importlib
import signal
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.serialization import deserialize_message

from arm_common.errors import EXIT_RECORDING, describe_os_error
from arm_common.node_runtime import LockstepNode, NodeStartError, declare_parameters, main_for, qos_for
from arm_recording.qos_profiles import qos_profiles_yaml
from arm_recording.parameters import RECORDER_PARAMETERS, RUN_TOPICS, SPLIT_SETTINGS
from arm_recording.ready_gate import ReadyGate, ready_line
from arm_recording.recorder import STATUS_TOPIC, Recorder, default_bag, read_run_info

POLL_S = 0.05
# The launcher's stop signals, and the kernel's SIGTERM when the launcher dies (arm_common.launcher_death).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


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
    ends_with_run = False      # it closes once the run's nodes have left (arm_recording.end_of_run)

    def __init__(self, own_signals: bool = True, composed: bool = False, **node_options):
        super().__init__("recorder", **node_options)
        c = self.cfg = declare_parameters(self, RECORDER_PARAMETERS)
        bag = c["bag"] or str(default_bag())
        info = read_run_info(c["run_info"])
        if own_signals:   # a stop signal waits until the handlers that close the bag are there (below)
            signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            # Composed in one process with the publishers: they stay until the recorder is done.
            self.recorder = Recorder(bag, c["topics"], info, c["chunk_size"], offered_qos, composed,
                                     self.get_logger(), self.on_failed, split={k: c[k] for k in SPLIT_SETTINGS})
        except OSError as err:
            raise NodeStartError(f"recorder: cannot write the bag {bag}: {describe_os_error(err)}",
                                 EXIT_RECORDING) from err
        if not c["bag"]:
            self.get_logger().info(f"recording to {bag} (no bag parameter given)")
        self.readers = {topic: self.create_subscription(
            message_class(RUN_TOPICS[topic]), topic, self._reader(topic), record_qos(topic), raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=self._loss_counter(topic)))
            for topic in self.recorder.subscribed}
        self.gate = ReadyGate(self.recorder.run_nodes - {self.get_name()})
        self.subscribe_ready(self.gate.on_announced)
        self.create_timer(POLL_S, self.on_poll)
        if own_signals:
            for sig in STOP_SIGNALS:
                signal.signal(sig, self.on_signal)
            signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)

    def _reader(self, topic):
        def take(raw: bytes):
            if topic == STATUS_TOPIC:
                self.on_status(raw)
            self.recorder.record(topic, raw)
        return take

    def _loss_counter(self, topic):
        def on_lost(status) -> None:
            # The run's writers keep the last RUN_QOS_DEPTH samples (node_runtime): a reader stalled longer
            # (the recorder stopped, or starved of CPU) loses the older ones, and DDS says so here.
            self.recorder.on_lost(topic, status.total_count)
            self.get_logger().error(f"lost {status.total_count} {topic} messages: the recording has a gap",
                                    throttle_duration_sec=1.0)
        return on_lost

    def on_status(self, raw: bytes) -> None:
        try:
            msg = deserialize_message(raw, DiagnosticArray)
        except Exception:   # any other participant may publish on /diagnostics: not the sim's, then
            return
        for status in msg.status:
            self.recorder.on_status(status.name, [v.key for v in status.values])

    def on_failed(self) -> None:
        self.exit_code, self.done = EXIT_RECORDING, True

    def on_signal(self, signum=None, frame=None):
        self.recorder.end.on_signal(time.monotonic())

    def on_built(self) -> None:
        self.gate.start(time.monotonic())

    def announce_when_matched(self) -> None:
        matched = {t: r.get_publisher_count() for t, r in self.readers.items()}
        missing = self.gate.missing(matched)
        if missing:
            if self.gate.overdue(time.monotonic()):
                self.get_logger().warning(f"not ready yet, waiting for: {missing}", throttle_duration_sec=5.0)
            return
        self.announce_ready()
        self.get_logger().info(ready_line(matched))

    def on_poll(self):
        if self.gate.waiting:
            self.announce_when_matched()
        if self.recorder.may_close(self.get_node_names,
                                   lambda: any(self.count_publishers(t) > 0 for t in self.recorder.topics)):
            if self.recorder.close():
                self.exit_code, self.done = self.recorder.exit_code, True

    def close(self, ack_timeout_s: float = 0.0):
        if not self.recorder.failed:   # stopped otherwise than by its own end of run (rclpy shut down, a container)
            self.recorder.close()


main = main_for(RecorderNode, own_signals=True)
