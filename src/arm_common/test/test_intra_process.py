"""A container's in-process delivery (arm_common.intra_process), with stand-ins for the executor, the
publishers and the nodes: routing at connect(), order, DDS only for readers outside, a failing callback, a
node that leaves, the drain handing the executor back. The real containers run in the conformance suite."""
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from arm_common import intra_process
from arm_common.node_runtime import LATCHED_QOS, RUN_QOS


class Executor:
    """Queues tasks as the EventsExecutor does; `run()` runs them in order until none is left."""

    def __init__(self):
        self.tasks = []

    def create_task(self, fn, *args):
        self.tasks.append((fn, args))

    def run(self) -> int:
        ran = 0
        while self.tasks:
            fn, args = self.tasks.pop(0)
            fn(*args)
            ran += 1
        return ran


class Publisher:
    def __init__(self, topic, outside_readers=0):
        self.topic_name, self.outside_readers, self.sent_to_dds = topic, outside_readers, []

    def publish(self, msg):
        self.sent_to_dds.append(msg)

    def get_subscription_count(self):
        return self.outside_readers


class DdsSubscription:
    def __init__(self, topic):
        self.topic = topic

    def get_publisher_count(self):
        return 7


class Node:
    def __init__(self):
        self.dds_subscriptions = []

    def create_dds_subscription(self, msg_type, topic, callback, qos, raw=False):
        self.dds_subscriptions.append((topic, raw))
        return DdsSubscription(topic)


@pytest.fixture
def bus():
    return intra_process.IntraProcess(Executor())


def reader(bus, node, topic, got):
    return bus.add_subscription(node, None, topic, got.append, RUN_QOS, {"raw": True})


def test_only_volatile_raw_endpoints_are_routed_in_process():
    assert intra_process.routes_locally(RUN_QOS)
    assert not intra_process.routes_locally(RUN_QOS, raw=False)
    assert not intra_process.routes_locally(LATCHED_QOS)
    assert not intra_process.routes_locally(QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))


def test_a_reader_of_a_topic_published_here_gets_its_bytes_in_order_and_dds_only_an_outside_reader(
        bus, monkeypatch):
    monkeypatch.setattr(intra_process, "OUTSIDE_POLL_S", 0.0)   # DDS's matches asked at every publish
    pub, node, got = Publisher("/joint_states"), Node(), []
    bus.add_publisher(pub)
    sub = reader(bus, node, "/joint_states", got)
    bus.connect()
    assert node.dds_subscriptions == [] and sub.get_publisher_count() == 1
    assert bus.local_readers("/joint_states") == 1 and bus.local_readers("/clock") == 0
    pub.publish(b"one")
    pub.publish(b"two")
    assert got == [] and pub.sent_to_dds == []   # nothing is delivered inside publish(); no reader outside
    bus.executor.run()
    assert got == [b"one", b"two"]
    pub.outside_readers = 1                      # `ros2 topic echo` matched
    pub.publish(b"three")
    bus.executor.run()
    assert got[-1] == b"three" and pub.sent_to_dds == [b"three"]


def test_a_reader_of_a_topic_published_elsewhere_reads_it_from_dds(bus):
    node, got = Node(), []
    sub = reader(bus, node, "/arm/current/feedback", got)
    bus.connect()
    assert node.dds_subscriptions == [("/arm/current/feedback", True)]
    assert sub.get_publisher_count() == 7         # what DDS matched


def test_a_typed_message_reaches_the_readers_here_as_its_cdr(bus):
    pub, got = Publisher("/x"), []
    bus.add_publisher(pub)
    reader(bus, Node(), "/x", got)
    bus.connect()
    pub.publish(String(data="hello"))
    bus.executor.run()
    assert deserialize_message(got[0], String).data == "hello"


def test_a_callback_that_raises_is_held_for_the_container_and_what_was_sent_still_reaches_the_others(bus):
    pub, node, got = Publisher("/clock"), Node(), []

    def fails(data):
        raise ZeroDivisionError("in a node's callback")
    bus.add_publisher(pub)
    bus.add_subscription(node, None, "/clock", fails, RUN_QOS, {})
    reader(bus, Node(), "/clock", got)
    bus.connect()
    pub.publish(b"a")
    bus.executor.run()           # the task itself does not raise (the EventsExecutor would die of it)
    assert bus.failed.done() and got == []   # delivery stops at the failure until the container has it
    with pytest.raises(ZeroDivisionError):
        bus.raise_failure()
    bus.raise_failure()          # once
    bus.disconnect(node)         # the container removes the failed node before it spins again
    bus.executor.run()
    assert got == [b"a"]         # nothing sent before the failure is lost for the others
    pub.publish(b"b")
    bus.executor.run()
    assert got == [b"a", b"b"]


def test_a_node_that_left_gets_nothing_more_even_what_was_queued_for_it(bus):
    pub, gone, stays, got_gone, got_stays = Publisher("/clock"), Node(), Node(), [], []
    bus.add_publisher(pub)
    reader(bus, gone, "/clock", got_gone)
    reader(bus, stays, "/clock", got_stays)
    bus.connect()
    pub.publish(b"a")
    bus.disconnect(gone)
    bus.executor.run()
    assert got_gone == [] and got_stays == [b"a"]
    assert bus.local_readers("/clock") == 1


def test_the_delivery_hands_the_executor_back_after_its_budget(bus, monkeypatch):
    monkeypatch.setattr(intra_process, "DRAIN_BUDGET_S", -1.0)   # spent after every message
    pub, got = Publisher("/clock"), []
    bus.add_publisher(pub)
    reader(bus, Node(), "/clock", got)
    bus.connect()
    for i in range(3):
        pub.publish(bytes([i]))
    assert len(bus.executor.tasks) == 1          # one task is scheduled for the three
    assert bus.executor.run() == 4               # a message a task, and the last finds the queue empty
    assert got == [b"\x00", b"\x01", b"\x02"]
    pub.publish(b"again")                        # the queue ran dry: the next message schedules a task
    assert len(bus.executor.tasks) == 1


def test_dds_is_asked_for_readers_outside_at_the_first_publish_and_then_at_most_every_poll(bus, monkeypatch):
    asked = []
    pub = Publisher("/clock", outside_readers=1)
    pub.get_subscription_count = lambda: asked.append(1) or 1
    now = [100.0]
    monkeypatch.setattr(intra_process.time, "monotonic", lambda: now[0])
    bus.add_publisher(pub)
    bus.connect()
    pub.publish(b"a")
    pub.publish(b"b")
    now[0] += 1.5 * intra_process.OUTSIDE_POLL_S
    pub.publish(b"c")
    assert len(asked) == 2 and pub.sent_to_dds == [b"a", b"b", b"c"]


def test_a_background_reader_is_served_after_the_loops_readers_or_once_its_backlog_is_full(bus, monkeypatch):
    monkeypatch.setattr(intra_process, "BACKGROUND_BACKLOG", 3)
    state, command, order = Publisher("/joint_states"), Publisher("/arm/motor_current"), []
    bus.add_publisher(state)
    bus.add_publisher(command)
    bus.add_subscription(Node(), None, "/joint_states",
                         lambda d: (order.append(("controller", d)), command.publish(d)), RUN_QOS, {})
    bus.add_subscription(Node(), None, "/arm/motor_current", lambda d: order.append(("sim", d)), RUN_QOS, {})
    for topic in ("/joint_states", "/arm/motor_current"):
        bus.add_subscription(Node(), None, topic, lambda d, t=topic: order.append(("recorder " + t, d)), RUN_QOS,
                             {}, background=True)
    bus.connect()
    state.publish(b"k")
    bus.executor.run()
    # The command reaches the sim before the recorder writes the state it answers.
    assert order == [("controller", b"k"), ("sim", b"k"), ("recorder /joint_states", b"k"),
                     ("recorder /arm/motor_current", b"k")]
    order.clear()
    for i in range(5):                      # the loop's queue never empty: the backlog bounds the wait
        state.publish(bytes([i]))
    bus.executor.run()
    assert len(order) == 20
    recorded = [d for who, d in order if who == "recorder /joint_states"]
    assert recorded == [bytes([i]) for i in range(5)]   # in publish order
    first_write = next(i for i, (who, _) in enumerate(order) if who.startswith("recorder"))
    assert first_write < 10                 # without the backlog: only after the 10 loop deliveries


def test_what_goes_to_readers_outside_waits_behind_the_loop_and_is_sent_before_the_publishers_close(
        bus, monkeypatch):
    monkeypatch.setattr(intra_process, "OUTSIDE_POLL_S", 0.0)
    sim, driver, order = Node(), Node(), []
    state, command = Publisher("/joint_states", outside_readers=1), Publisher("/arm/motor_current", outside_readers=1)
    state.publish = lambda d: order.append(("dds /joint_states", d))
    command.publish = lambda d: order.append(("dds /arm/motor_current", d))
    bus.add_publisher(state, sim)
    bus.add_publisher(command, driver)
    bus.add_subscription(driver, None, "/joint_states",
                         lambda d: (order.append(("driver", d)), command.publish(d)), RUN_QOS, {})
    bus.add_subscription(sim, None, "/arm/motor_current", lambda d: order.append(("sim", d)), RUN_QOS, {})
    bus.connect()
    state.publish(b"k")
    bus.executor.run()
    # The command reaches the sim before either message goes to the recorder in another process.
    assert order == [("driver", b"k"), ("sim", b"k"), ("dds /joint_states", b"k"), ("dds /arm/motor_current", b"k")]
    order.clear()
    state.publish(b"last")        # the run ends before the executor runs again
    bus.disconnect(driver)        # a node that left: what it would have sent is not sent for it
    bus.send_outside_now()
    assert order == [("dds /joint_states", b"last")]
