"""In-process delivery of the per-step topics between the nodes of one container, as rclcpp's intra-process
communication does for a component container.

rclpy has none: two nodes in one process still meet through DDS, and every per-step message then costs its
publish into a reader's history, the executor's event, a take and a copy to Python, once per reader in the
process. A container (arm_bringup.composed) makes one `IntraProcess` before it builds its nodes. A
`LockstepNode` then hands it every publisher and raw reader of a per-step topic (volatile QoS); once all nodes
are built, `connect()` routes each reader of a topic that a node of this process publishes to that publisher
directly, and gives the other readers their DDS subscription. A local message is the very bytes the publisher
was given, delivered by an executor task, in publish order for each reader, on the executor's thread (a
publish from the sim's clock thread too). A background reader (the recorder's) is served after the loop's.
A message goes to DDS as well whenever a reader outside the process has matched (another container,
`ros2 topic echo`, `arm watch`): the topics are volatile, so that reader misses nothing it would have had.
That publish waits as a background reader when the topic has readers here too: in real time the loop's
command is then not held behind the sending of its step's messages to a recorder in another process.

A reader routed here reads that topic only from this process's publishers: a run has one publisher per
per-step topic, so a container that holds it holds the only one.
"""
from __future__ import annotations

import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

from rclpy.qos import DurabilityPolicy
from rclpy.serialization import serialize_message
from rclpy.task import Future

_current: "IntraProcess | None" = None
# How long one executor task delivers before it hands the executor back (its timers, DDS, signals): a lockstep
# loop inside one process never runs out of messages.
DRAIN_BUDGET_S = 0.002
# How often a publisher asks DDS whether a reader outside the process has matched (asking costs a few µs, a
# per-step publish would ask a thousand times a second). A reader that joins a running stack gets the
# stream this much later; every reader of the run itself has matched before step 0 (arm_common.readiness).
OUTSIDE_POLL_S = 0.02
# A background reader (the recorder: it takes what the loop has sent) is served once the loop's own messages
# are delivered, or when this many wait for it: in real time the command then is not queued behind the
# recording of its step, and in lockstep, where the loop's queue never runs dry, the recording keeps up.
BACKGROUND_BACKLOG = 64


def current() -> "IntraProcess | None":
    """The container's delivery, or None in a process of one node."""
    return _current


def routes_locally(qos, raw: bool = True) -> bool:
    """A per-step topic's endpoint (volatile; the latched and status topics stay on DDS), read as bytes."""
    return raw and qos.durability == DurabilityPolicy.VOLATILE


@dataclass(eq=False)
class LocalSubscription:
    """A node's reader of a per-step topic in a container: routed here, or to DDS, at `connect()`."""
    node: object
    msg_type: type
    topic_name: str
    callback: Callable[[bytes], None]
    qos_profile: object
    dds_keywords: dict           # the rest of its DDS subscription's arguments (raw=True, event callbacks...)
    background: bool = False     # served after the loop's own readers (intra_process.BACKGROUND_BACKLOG)
    local_writers: int = 0       # the publishers of this process it reads (0: it reads from DDS)
    dds: object = None           # its DDS subscription when no publisher of the topic is in this process
    live: bool = True

    def get_publisher_count(self) -> int:
        return self.local_writers if self.dds is None else self.dds.get_publisher_count()


@dataclass(eq=False)
class _OutsideSend:
    """A publisher's DDS publish of a message for readers outside the process, queued as a background reader."""
    node: object
    callback: Callable[[bytes], None]
    background: bool = True
    live: bool = True


@dataclass(eq=False)
class _Topic:
    publishers: list = field(default_factory=list)
    readers: list = field(default_factory=list)
    sends: list = field(default_factory=list)


class _OutsideReaders:
    """Whether a publisher has a reader outside the process, asked of DDS at most every OUTSIDE_POLL_S (and
    at its first publish)."""

    def __init__(self, publisher):
        self.publisher, self.count, self.asked_at = publisher, 0, -math.inf

    def __call__(self) -> bool:
        now = time.monotonic()
        if now - self.asked_at >= OUTSIDE_POLL_S:
            self.count, self.asked_at = self.publisher.get_subscription_count(), now
        return self.count > 0


class IntraProcess:
    """The per-step topics of one container's nodes. Messages wait in a queue, in publish order, and an
    executor task delivers them (a task per message would cost more than DDS: rclpy's tasks are Python
    futures). A callback that raises is held in `failure` (an executor task must not raise: rclpy 7.1.6's
    EventsExecutor dies of it) and completes `failed`; the container raises it again as its own
    (`raise_failure`)."""

    def __init__(self, executor):
        self.executor = executor
        self.topics: dict[str, _Topic] = {}
        self.pending: list[LocalSubscription] = []
        self.failure: BaseException | None = None
        self.failed = Future()
        self._queue: deque = deque()
        self._background: deque = deque()
        self._lock = threading.Lock()   # the sim's clock thread publishes too
        self._scheduled = False         # a delivery task is queued or running

    def topic(self, name: str) -> _Topic:
        return self.topics.setdefault(name, _Topic())

    def add_publisher(self, publisher, node=None) -> None:
        """Deliver what `node`'s `publisher` sends to this process's readers of its topic too."""
        topic = self.topic(publisher.topic_name)
        topic.publishers.append(publisher)
        readers, to_dds = topic.readers, publisher.publish   # readers: filled at connect()
        outside = _OutsideReaders(publisher)
        send = _OutsideSend(node, to_dds)
        topic.sends.append(send)

        def publish(msg) -> None:
            # Volatile topics: a reader outside that joins later misses nothing it would have had.
            if not readers:
                if outside():
                    to_dds(msg)   # nothing here waits for it
                return
            data = msg if isinstance(msg, bytes) else serialize_message(msg)
            self._enqueue((*readers, send) if outside() else readers, data)
        publisher.publish = publish

    def add_subscription(self, node, msg_type, topic: str, callback, qos_profile, dds_keywords: dict,
                         background: bool = False) -> LocalSubscription:
        """A reader whose route is decided at `connect()` (rclpy's `create_subscription` arguments)."""
        reader = LocalSubscription(node, msg_type, topic, callback, qos_profile, dds_keywords, background)
        self.pending.append(reader)
        return reader

    def connect(self) -> None:
        """Once every node is built: route each pending reader locally or to DDS."""
        for reader in self.pending:
            topic = self.topic(reader.topic_name)
            if topic.publishers:
                reader.local_writers = len(topic.publishers)
                topic.readers.append(reader)
            else:
                reader.dds = reader.node.create_dds_subscription(reader.msg_type, reader.topic_name, reader.callback,
                                                                 reader.qos_profile, **reader.dds_keywords)
        self.pending.clear()

    def local_readers(self, topic: str) -> int:
        return len(self.topics[topic].readers) if topic in self.topics else 0

    def disconnect(self, node) -> None:
        """A node leaves the process (destroyed): nothing more is delivered to it, nor sent for it."""
        for topic in self.topics.values():
            for reader in [r for r in topic.readers if r.node is node]:
                reader.live = False
                topic.readers.remove(reader)
            for send in topic.sends:
                if send.node is node:
                    send.live = False

    def send_outside_now(self) -> None:
        """Send what still waits for readers outside the process, before its publishers close (their readers
        in other processes wait for the run's nodes to leave, and then for nothing more)."""
        with self._lock:
            sends = [(r, d) for r, d in self._background if isinstance(r, _OutsideSend)]
            self._background = deque((r, d) for r, d in self._background if not isinstance(r, _OutsideSend))
        for send, data in sends:
            if send.live:
                send.callback(data)

    def _enqueue(self, readers: list, data: bytes) -> None:
        with self._lock:
            for reader in readers:
                (self._background if reader.background else self._queue).append((reader, data))
            if self._scheduled:
                return
            self._scheduled = True
        self.executor.create_task(self._drain)

    def _drain(self) -> None:
        deadline = time.perf_counter() + DRAIN_BUDGET_S
        while True:
            with self._lock:
                if self._queue and len(self._background) < BACKGROUND_BACKLOG:
                    reader, data = self._queue.popleft()
                elif self._background:
                    reader, data = self._background.popleft()
                elif self._queue:
                    reader, data = self._queue.popleft()
                else:
                    self._scheduled = False
                    return
            if reader.live:
                try:
                    reader.callback(data)
                except BaseException as err:   # noqa: BLE001 - raised again by the container, on its thread
                    self.failure = err
                    if not self.failed.done():
                        self.failed.set_result(None)
                    return   # still scheduled: the rest is delivered once the container has removed the node
            if time.perf_counter() > deadline:
                self.executor.create_task(self._drain)   # still scheduled: the rest waits its turn
                return

    def raise_failure(self) -> None:
        """Raise the failure of a callback here (once): the container handles it as its own, and removes the
        node that failed before it spins again. What is still queued for the others is delivered then."""
        err, self.failure = self.failure, None
        if err is None:
            return
        with self._lock:
            self._scheduled = bool(self._queue or self._background)
        if self._scheduled:
            self.executor.create_task(self._drain)
        raise err


def install(executor) -> IntraProcess:
    """This process is a container: its nodes built from now on deliver their per-step topics in-process."""
    global _current
    _current = IntraProcess(executor)
    return _current
