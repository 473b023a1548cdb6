"""A node built in-process in a private ROS context (a leased ROS_DOMAIN_ID, loopback only), beside a probe
node that publishes real messages to it and records what it answers: the `ros` fixture of the arms' node tests."""
import os
import time

import pytest


class NodeHarness:
    """A node of this package built in-process in a private ROS context (a leased ROS_DOMAIN_ID, loopback
    only), beside a probe node that publishes real messages to it and records what it answers."""

    def __init__(self, context):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.probe = rclpy.create_node("probe", context=context)
        self.executor.add_node(self.probe)
        self.nodes = []

    def start(self, node_class, **parameters):
        """The node, built with `parameters` as its overrides (as a params file gives them)."""
        from rclpy.parameter import Parameter
        node = node_class(context=self.context,
                          parameter_overrides=[Parameter(k, value=v) for k, v in parameters.items()])
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def publisher(self, msg_type, topic, qos=None):
        from arm_common.node_runtime import RUN_QOS
        return self.probe.create_publisher(msg_type, topic, qos or RUN_QOS)

    def recorder(self, msg_type, topic, qos=None):
        """The messages the probe receives on `topic`, in order (a list that grows as the executor spins)."""
        from arm_common.node_runtime import RUN_QOS
        got = []
        self.probe.create_subscription(msg_type, topic, got.append, qos or RUN_QOS)
        return got

    def spin_until(self, done, timeout=20.0, what="the condition"):
        deadline = time.monotonic() + timeout
        while not done():
            assert time.monotonic() < deadline, f"{what} not met within {timeout} s"
            self.executor.spin_once(timeout_sec=0.02)

    def matched(self, *publishers):
        """Spin until every publisher reaches a subscriber (DDS discovery)."""
        self.spin_until(lambda: all(p.get_subscription_count() > 0 for p in publishers), what="matching")

    def close(self):
        self.executor.shutdown()
        for node in [*self.nodes, self.probe]:
            node.destroy_node()


@pytest.fixture
def ros():
    """A NodeHarness in a private context on a leased domain."""
    rclpy = pytest.importorskip("rclpy")
    from arm_bringup.launcher import DomainLease
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    lease = DomainLease()
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=lease.domain)
    harness = NodeHarness(context)
    try:
        yield harness
    finally:
        harness.close()
        rclpy.shutdown(context=context)
        lease.release()
