"""A test's own ROS 2 participant that joins a run's domain and injects messages into it.

Injection is timed by the run's /clock and only once the intended reader has matched our writer: a
message published before the match may arrive after the step it was meant for, or never."""
from __future__ import annotations

import threading
import time

import rclpy
import rclpy.experimental
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from arm_common.node_runtime import RUN_QOS


class Injector:
    def __init__(self, domain: int, topics: list[str]):
        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("injector", context=self.ctx)
        self.pubs = {t: self.node.create_publisher(JointState, t, RUN_QOS) for t in topics}
        self.clock_ns = None
        self.on_clock = None          # on_clock(t_ns) runs in the spin thread after every /clock
        # Depth 1: only the clock as it is now, never a backlog of old stamps mistaken for the present.
        now_only = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                              history=HistoryPolicy.KEEP_LAST, depth=1)
        self.node.create_subscription(Clock, "/clock", self._clock, now_only)
        self.executor = rclpy.experimental.EventsExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._spinner = threading.Thread(target=self._spin, daemon=True)
        self._spinner.start()

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def _clock(self, msg: Clock):
        self.clock_ns = msg.clock.sec * 10**9 + msg.clock.nanosec
        if self.on_clock is not None:
            self.on_clock(self.clock_ns)

    def matched(self, topic: str, *node_names: str) -> bool:
        """True once every named node's subscription on `topic` is in the graph and matched to our writer."""
        readers = {info.node_name for info in self.node.get_subscriptions_info_by_topic(topic)}
        return (all(n in readers for n in node_names)
                and self.pubs[topic].get_subscription_count() >= len(node_names))

    def publish(self, topic: str, msg: JointState):
        self.pubs[topic].publish(msg)

    def close(self):
        self._stop.set()
        self._spinner.join()
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def wait_until(condition, timeout=60.0, what="condition"):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)
