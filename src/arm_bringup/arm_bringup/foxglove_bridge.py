"""`foxglove_bridge`: the run's topics served live over the Foxglove WebSocket protocol (foxglove-sdk).

Each topic is a channel of CDR messages with its full `ros2msg` definition as the schema (what rosbag2's MCAP
holds), so Foxglove decodes them as it decodes a bag. The node reads the run without touching it: best-effort
readers (a slow viewer never holds back the lockstep's reliable writers), and the server advertises no
capability, so no client can publish, set a parameter or call a service. It listens on 127.0.0.1 unless
`host` says otherwise.
"""
from __future__ import annotations

import foxglove
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from arm_bringup.foxglove_bridge_parameters import BRIDGE_PARAMETERS
from arm_common.node_runtime import LockstepNode, NodeStartError, declare_parameters, main_for
from arm_recording.message_definitions import full_text
from arm_recording.parameters import RUN_TOPICS
from arm_recording.recorder_node import message_class

VIEW_QOS = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE,
                      history=HistoryPolicy.KEEP_LAST, depth=10)


class FoxgloveBridgeNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("foxglove_bridge", **node_options)
        c = self.cfg = declare_parameters(self, BRIDGE_PARAMETERS)
        topics = [t for t in c["topics"].split(",") if t]
        unknown = [t for t in topics if t not in RUN_TOPICS]
        if unknown:
            raise NodeStartError(f"foxglove_bridge: parameter 'topics' names {', '.join(unknown)}: allowed "
                                 f"{', '.join(RUN_TOPICS)}")
        try:
            self.server = foxglove.start_server(name="arm", host=c["host"], port=c["port"], capabilities=[])
        except Exception as err:   # the SDK reports a port in use or a bad address as a RuntimeError
            raise NodeStartError(f"foxglove_bridge: cannot listen on {c['host']}:{c['port']} ({err}): choose "
                                 "another foxglove_port or foxglove_host") from err
        self.channels = {}
        for topic in topics:
            type_name = RUN_TOPICS[topic]
            schema = foxglove.Schema(name=type_name, encoding="ros2msg", data=full_text(type_name).encode())
            channel = self.channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="cdr")
            self.create_subscription(message_class(type_name), topic, channel.log, VIEW_QOS, raw=True)
        self.get_logger().info(f"serving {len(topics)} topics to Foxglove at ws://{c['host']}:{self.server.port}")

    def on_built(self) -> None:
        pass   # a viewer, not a node of the run: the run neither waits for it nor records its endpoints

    def close(self, ack_timeout_s: float = 0.0):
        self.server.stop()


main = main_for(FoxgloveBridgeNode)
