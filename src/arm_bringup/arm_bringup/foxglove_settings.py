"""The `foxglove` launch settings: the run's topics served live over the Foxglove WebSocket protocol by one more
node, `foxglove_bridge` (arm_bringup.foxglove_bridge). No ROS here: the launcher and the docs read these."""
from __future__ import annotations

from arm_common.parameters import Param, validate
from arm_common.system import NodeSpec

FOXGLOVE_SETTINGS = (
    Param("foxglove", "bool", False, "true: serve the run's topics live to Foxglove (WebSocket, read only)"),
    Param("foxglove_host", "str", "127.0.0.1", "address the Foxglove server listens on (0.0.0.0: every "
          "interface; the server only reads, but anyone who reaches it sees the run)"),
    Param("foxglove_port", "int", 8765, "TCP port of the Foxglove server", min=1, max=65535),
)
SETTING_NAMES = tuple(p.name for p in FOXGLOVE_SETTINGS)


def bridge_spec(settings: dict) -> NodeSpec | None:
    """The bridge node of a run whose settings say foxglove=true, else None; ParameterError names a bad value."""
    chosen = validate(FOXGLOVE_SETTINGS, {k: settings[k] for k in SETTING_NAMES if k in settings})
    if not chosen["foxglove"]:
        return None
    from arm_bringup.foxglove_bridge_parameters import BRIDGE_PARAMETERS
    params = {"host": chosen["foxglove_host"], "port": chosen["foxglove_port"]}
    return NodeSpec("arm_bringup", "foxglove_bridge", "foxglove_bridge", validate(BRIDGE_PARAMETERS, params),
                    BRIDGE_PARAMETERS)
