"""The foxglove_bridge node's parameter schema (no ROS here)."""
from arm_common.parameters import Param
from arm_recording.parameters import RUN_TOPICS

BRIDGE_PARAMETERS = (
    Param("host", "str", "127.0.0.1", "address to listen on"),
    Param("port", "int", 8765, "TCP port to listen on", min=1, max=65535),
    Param("topics", "str", ",".join(RUN_TOPICS), "comma-separated topics to serve"),
)
