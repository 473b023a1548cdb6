"""`foxglove_bridge`: the run's topics served live over the Foxglove WebSocket protocol (foxglove-sdk).

Each topic is a channel of CDR messages with its full `ros2msg` definition as the schema (what rosbag2's MCAP
holds), so Foxglove decodes them as it decodes a bag. The node reads the run without touching it: best-effort
readers of the per-step topics (a slow viewer never holds back the lockstep's reliable writers), and the server
advertises no capability, so no client can publish, set a parameter or call a service. It listens on 127.0.0.1
unless `host` says otherwise.

The latched topics (/robot_description, the controller's design, the run's description, /diagnostics) are read
as their writers latch them, so the bridge gets them however late it starts; and a client that subscribes to one
gets its last message at once (Foxglove's URDF panel needs /robot_description, published once at the start).
"""
from __future__ import annotations

import foxglove
from foxglove.websocket import ServerListener
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from arm_bringup.foxglove_bridge_parameters import BRIDGE_PARAMETERS
from arm_common.node_runtime import LATCHED_TOPICS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_recording.message_definitions import full_text
from arm_recording.parameters import RUN_TOPICS
from arm_recording.recorder_node import message_class

VIEW_QOS = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE,
                      history=HistoryPolicy.KEEP_LAST, depth=10)


class LatchedChannels(ServerListener):
    """The last message of each latched topic, logged again on its channel when a client subscribes to it (the
    clients already subscribed get it twice: a latched message is a state, not an event)."""

    def __init__(self):
        self.channels: dict[str, foxglove.Channel] = {}
        self.last: dict[str, bytes] = {}

    def keep(self, topic: str, channel: foxglove.Channel):
        """The subscription callback of a latched topic: its message logged, and kept."""
        def log(data: bytes) -> None:
            self.last[topic] = data
            channel.log(data)
        self.channels[topic] = channel
        return log

    def on_subscribe(self, client, channel) -> None:
        data = self.last.get(channel.topic)
        if data is not None:
            self.channels[channel.topic].log(data)


class FoxgloveBridgeNode(LockstepNode):
    ends_with_run = False   # a viewer: it stays for the next run, or a replay's end of run
    def __init__(self, **node_options):
        super().__init__("foxglove_bridge", **node_options)
        c = self.cfg = declare_parameters(self, BRIDGE_PARAMETERS)
        topics = [t for t in c["topics"].split(",") if t]
        unknown = [t for t in topics if t not in RUN_TOPICS]
        if unknown:
            raise NodeStartError(f"foxglove_bridge: parameter 'topics' names {', '.join(unknown)}: allowed "
                                 f"{', '.join(RUN_TOPICS)}")
        self.latched = LatchedChannels()
        try:
            self.server = foxglove.start_server(name="arm", host=c["host"], port=c["port"], capabilities=[],
                                                server_listener=self.latched)
        except Exception as err:   # the SDK reports a port in use or a bad address as a RuntimeError
            raise NodeStartError(f"foxglove_bridge: cannot listen on {c['host']}:{c['port']} ({err}): choose "
                                 "another foxglove_port or foxglove_host") from err
        self.channels = {}
        for topic in topics:
            type_name = RUN_TOPICS[topic]
            schema = foxglove.Schema(name=type_name, encoding="ros2msg", data=full_text(type_name).encode())
            channel = self.channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="cdr")
            if topic in LATCHED_TOPICS:
                self.create_subscription(message_class(type_name), topic, self.latched.keep(topic, channel),
                                         LATCHED_TOPICS[topic], raw=True)
            else:
                self.create_subscription(message_class(type_name), topic, channel.log, VIEW_QOS, raw=True)
        self.get_logger().info(f"serving {len(topics)} topics to Foxglove at ws://{c['host']}:{self.server.port}")

    def on_built(self) -> None:
        pass   # a viewer, not a node of the run: the run neither waits for it nor records its endpoints

    def close(self, ack_timeout_s: float = 0.0):
        self.server.stop()


main = main_for(FoxgloveBridgeNode)
