"""In-process rclpy for the node tests of several packages: a context of its own on a leased ROS_DOMAIN_ID
(loopback only), and a probe node that drives the node under test with real messages and keeps what it
publishes. A package's conftest.py imports the fixtures it uses from here."""
import time
from collections import defaultdict

import pytest


@pytest.fixture
def ros_context(monkeypatch):
    rclpy = pytest.importorskip("rclpy")
    from arm_bringup.launcher import DomainLease
    lease = DomainLease()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(lease.domain))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=lease.domain)
    yield context
    rclpy.try_shutdown(context=context)
    lease.release()


class Probe:
    """The rest of the run: publishes raw CDR bytes, keeps every raw message of the topics it reads (`got`), and
    spins itself and the node under test on one executor."""

    def __init__(self, context, node):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.node, self.under_test = rclpy.create_node("probe", context=context), node
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.executor.add_node(node)
        self.got, self._publishers, self._subscriptions = defaultdict(list), {}, []

    def listen(self, msg_type, topic, qos=None, callback=None):
        """Keep `topic`'s messages (and call `callback(raw)` on each) once the node's writer has matched."""
        from arm_common.node_runtime import qos_for

        def on_raw(raw):
            self.got[topic].append(raw)
            if callback is not None:
                callback(raw)
        sub = self.node.create_subscription(msg_type, topic, on_raw, qos or qos_for(topic), raw=True)
        self._subscriptions.append(sub)
        return sub

    def publisher(self, msg_type, topic, qos=None):
        from arm_common.node_runtime import qos_for
        if topic not in self._publishers:
            self._publishers[topic] = self.node.create_publisher(msg_type, topic, qos or qos_for(topic))
        return self._publishers[topic]

    def publish(self, msg_type, topic, raw: bytes) -> None:
        """Publish once the node under test reads the topic (a volatile sample before that is lost)."""
        pub = self.publisher(msg_type, topic)
        self.spin_until(lambda: pub.get_subscription_count() > 0, what=f"a reader of {topic}")
        pub.publish(raw)

    def spin_until(self, condition, timeout: float = 20.0, what: str = "the condition") -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, f"no {what} within {timeout} s"
            self.executor.spin_once(timeout_sec=0.005)

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.005)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.under_test.destroy_node()


@pytest.fixture
def probe_for(ros_context):
    """probe_for(node) -> a Probe spinning with `node`; both are destroyed after the test."""
    made = []

    def make(node):
        made.append(Probe(ros_context, node))
        return made[-1]
    yield make
    for probe in made:
        probe.close()
