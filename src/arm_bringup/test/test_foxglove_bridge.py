"""The foxglove_bridge node in this process, on a domain of its own (arm_bringup.foxglove_bridge): a topic published
in the run reaches its Foxglove channel as the CDR it was sent as, with the topic's full schema (read back from the
SDK's MCAP sink), and a bad topic or a port in use stops it with a message that says what to change."""
import socket
import time

import pytest

rclpy = pytest.importorskip("rclpy")
foxglove = pytest.importorskip("foxglove")
from rclpy.parameter import Parameter  # noqa: E402

from arm_common.node_runtime import NodeStartError  # noqa: E402
from node_probe import ros_context  # noqa: E402,F401  (the fixture `context` stands on)


@pytest.fixture
def context(ros_context):
    """An rclpy context on a leased domain, loopback only (tests/support/node_probe)."""
    return ros_context


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def closed_and_seen(node, publisher_node, executor, writer, path) -> list:
    """The bridge and the publisher closed, the SDK's MCAP sink closed: every (schema, channel, message) it got."""
    from mcap.reader import make_reader
    node.close()
    executor.shutdown()
    node.destroy_node()
    publisher_node.destroy_node()
    writer.close()
    with open(path, "rb") as f:
        return list(make_reader(f).iter_messages())


def bridge(context, **params):
    from arm_bringup.foxglove_bridge import FoxgloveBridgeNode
    return FoxgloveBridgeNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])


def test_a_run_topic_reaches_its_channel_as_the_same_bytes_with_its_schema(context, tmp_path):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from arm_bringup.foxglove_bridge import VIEW_QOS
    from arm_recording.message_definitions import full_text
    writer = foxglove.open_mcap(tmp_path / "seen.mcap")
    node = bridge(context, port=free_port(), topics="/joint_states")
    assert list(node.channels) == ["/joint_states"] and node.server.port > 0
    publisher_node = rclpy.create_node("publisher", context=context)
    publisher = publisher_node.create_publisher(JointState, "/joint_states", VIEW_QOS)
    message = JointState(name=["link1"], position=[0.5])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(publisher_node)
    deadline = time.monotonic() + 30
    while publisher.get_subscription_count() < 1 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    for _ in range(20):
        publisher.publish(message)
        executor.spin_once(timeout_sec=0.05)
    seen = closed_and_seen(node, publisher_node, executor, writer, tmp_path / "seen.mcap")
    assert seen, "no message reached the channel"
    schema, channel, first = seen[0]
    assert (channel.topic, channel.message_encoding, schema.name, schema.encoding) == (
        "/joint_states", "cdr", "sensor_msgs/msg/JointState", "ros2msg")
    assert schema.data.decode() == full_text("sensor_msgs/msg/JointState")
    received = deserialize_message(first.data, JointState)   # (serialize_message leaves its padding unset)
    assert (list(received.name), list(received.position)) == (["link1"], [0.5])


def test_a_topic_that_is_not_a_run_topic_is_refused_by_name(context):
    with pytest.raises(NodeStartError) as refused:
        bridge(context, port=free_port(), topics="/joint_states,/nosuch,/other")
    assert str(refused.value).startswith("foxglove_bridge: parameter 'topics' names /nosuch, /other: allowed /")


def test_a_port_in_use_is_refused_naming_the_settings_to_change(context):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(NodeStartError) as refused:
            bridge(context, port=port, topics="/joint_states")
    assert str(refused.value).startswith(f"foxglove_bridge: cannot listen on 127.0.0.1:{port} (")
    assert str(refused.value).endswith("): choose another foxglove_port or foxglove_host")


def test_the_bridge_is_no_node_of_the_run(context):
    node = bridge(context, port=free_port(), topics="")
    assert node.channels == {}
    node.on_built()        # it announces nothing: the run neither waits for it nor records it
    assert node._ready_pub is None
    node.close()
    node.destroy_node()


def test_a_latched_topic_published_before_the_bridge_reaches_it_and_each_new_subscriber(context, tmp_path):
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    from arm_common.node_runtime import ROBOT_DESCRIPTION_QOS
    writer = foxglove.open_mcap(tmp_path / "seen.mcap")
    publisher_node = rclpy.create_node("robot_state", context=context)
    publisher = publisher_node.create_publisher(String, "/robot_description", ROBOT_DESCRIPTION_QOS)
    publisher.publish(String(data="<robot name='a'/>"))              # once, before the bridge exists
    node = bridge(context, port=free_port(), topics="/robot_description,/joint_states")
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(publisher_node)
    deadline = time.monotonic() + 30
    while "/robot_description" not in node.latched.last and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    assert "/robot_description" in node.latched.last, "the latched description never reached the bridge"

    class View:                                                       # what the server hands its listener
        topic, id = "/robot_description", 1
    node.latched.on_subscribe(None, View())                          # a client subscribes: it gets it again
    View.topic = "/joint_states"
    node.latched.on_subscribe(None, View())                          # nothing kept for a per-step topic
    seen = [(channel.topic, message.data) for _, channel, message in
            closed_and_seen(node, publisher_node, executor, writer, tmp_path / "seen.mcap")]
    assert [topic for topic, _ in seen] == ["/robot_description", "/robot_description"]
    assert seen[0][1] == seen[1][1] and b"<robot name='a'/>" in seen[0][1]
