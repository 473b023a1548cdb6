"""A node's readiness poll while it closes (arm_common.node_runtime): once a stop signal has shut rclpy down,
or the node is destroyed, the poll that still fires publishes nothing and raises nothing (a `[FATAL]
Exception in 'timers' callback` under `ros2 launch`'s Ctrl-C); a real failure still raises."""
import pytest

rclpy = pytest.importorskip("rclpy")
from node_probe import ros_context  # noqa: E402,F401  (the fixture `context` stands on)


@pytest.fixture
def context(ros_context):
    """An rclpy context on a leased domain, loopback only (tests/support/node_probe)."""
    return ros_context


def announced_node(context):
    from arm_common.node_runtime import LockstepNode
    node = LockstepNode("closing", context=context)
    node.create_publisher(__import__("std_msgs.msg", fromlist=["String"]).String, "/x", 10)
    node.announce_ready()
    return node


def test_the_poll_after_rclpy_shut_down_publishes_nothing(context):
    node = announced_node(context)
    published = []
    node._ready_pub.publish = published.append
    node._announced_values = None   # a change to announce
    rclpy.shutdown(context=context)
    node._announce_matches()
    assert published == []


def test_the_poll_after_the_node_was_destroyed_publishes_nothing(context):
    node = announced_node(context)
    node.destroy_node()
    node._announce_matches(force=True)   # its publisher is gone: nothing to announce, nothing raised


def test_a_publisher_shut_down_under_the_poll_is_not_a_failure_but_a_real_one_is(context):
    node = announced_node(context)

    def failing(msg):
        raise RuntimeError("publisher's context is invalid")
    node._ready_pub.publish = failing
    with pytest.raises(RuntimeError):
        node._announce_matches(force=True)   # rclpy is up: a failure, said as one
    ok = [True, False]                       # up at the poll's start, shut down when it publishes
    type(node).context = property(lambda self: type("C", (), {"ok": lambda s: ok.pop(0)})())
    try:
        node._announce_matches(force=True)
    finally:
        del type(node).context
