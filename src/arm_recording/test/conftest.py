"""Fixtures of the rosbag2 format's tests: where message definitions come from, and the standard messages'
bytes from two sources (rosbags' serialiser, and a real rclpy publisher to a raw subscription: the bytes the
recorder sees), and a bag of them (known_bags)."""
import os
import time

import pytest

from arm_recording import message_definitions as md
from known_bags import (FAKE_MSGS, STANDARD_TOPICS, rclpy_message, rosbags_bytes, standard_classes,
                        standard_messages, write_fake_prefix, write_standard_bag)


@pytest.fixture(scope="session")
def prefixes(tmp_path_factory) -> tuple[str, ...]:
    """The installed message packages if there are any, else a fake prefix."""
    real = md.ament_prefixes()
    try:
        for type_name in STANDARD_TOPICS.values():
            md.find_interface_file(type_name, ".msg", real)
        return real
    except md.DefinitionNotFoundError:
        return (str(write_fake_prefix(tmp_path_factory.mktemp("fake_prefix"), FAKE_MSGS)),)


@pytest.fixture(scope="session")
def rclpy_node():
    """A node in its own context, on a private topic namespace (other runs share the domain)."""
    rclpy = pytest.importorskip("rclpy")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from rclpy.executors import SingleThreadedExecutor
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f"bag_format_test_{os.getpid()}", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    yield node, executor, f"/bag_format_test_{os.getpid()}"
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


@pytest.fixture(scope="session")
def rclpy_raw_bytes(rclpy_node) -> dict[str, list[bytes]]:
    """The bytes a raw=True subscription receives for each standard message, in order."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    node, executor, namespace = rclpy_node
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    received: dict[str, list[bytes]] = {topic: [] for topic in STANDARD_TOPICS}
    publishers = {}
    for topic, cls in standard_classes().items():
        publishers[topic] = node.create_publisher(cls, namespace + topic, qos)
        node.create_subscription(cls, namespace + topic,
                                 lambda data, t=topic: received[t].append(data), qos, raw=True)
    deadline = time.monotonic() + 10.0
    while any(p.get_subscription_count() == 0 for p in publishers.values()):
        assert time.monotonic() < deadline, "raw subscriptions never matched the publishers"
        executor.spin_once(timeout_sec=0.05)
    for topic, items in standard_messages().items():
        for k, (_, fields) in enumerate(items):
            publishers[topic].publish(rclpy_message(topic, fields))
            while len(received[topic]) <= k:
                assert time.monotonic() < deadline + 20.0, f"{topic}: message {k} never arrived"
                executor.spin_once(timeout_sec=0.05)
    return received


@pytest.fixture(scope="session", params=["rosbags_cdr", "rclpy_raw"])
def message_bytes(request) -> dict[str, list[tuple[int, bytes, dict]]]:
    """(log_time_ns, raw CDR, expected fields) per topic, from one of the two byte sources."""
    expected = standard_messages()
    if request.param == "rclpy_raw":
        raw = request.getfixturevalue("rclpy_raw_bytes")
    else:
        raw = {t: [rosbags_bytes(t, f) for _, f in items] for t, items in expected.items()}
    return {t: [(log, data, f) for (log, f), data in zip(items, raw[t])] for t, items in expected.items()}


@pytest.fixture(scope="session")
def standard_bag(tmp_path_factory, message_bytes, prefixes):
    """A bag directory of the standard messages (known_bags.write_standard_bag)."""
    return write_standard_bag(tmp_path_factory.mktemp("bags") / "run_a", message_bytes, prefixes)
