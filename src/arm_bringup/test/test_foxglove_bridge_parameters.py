"""The foxglove_bridge node's schema (arm_bringup.foxglove_bridge_parameters): loopback, Foxglove's port, and every
run topic by default; a port outside TCP's range is refused."""
import pytest

from arm_bringup.foxglove_bridge_parameters import BRIDGE_PARAMETERS
from arm_common.parameters import ParameterError, validate
from arm_recording.parameters import RUN_TOPICS


def test_the_defaults_serve_every_run_topic_on_loopback_at_8765():
    assert validate(BRIDGE_PARAMETERS, {}) == {"host": "127.0.0.1", "port": 8765, "topics": ",".join(RUN_TOPICS)}
    assert [p.type for p in BRIDGE_PARAMETERS] == ["str", "int", "str"]


@pytest.mark.parametrize("port, ok", [(0, False), (1, True), (65535, True), (65536, False)])
def test_the_port_is_a_tcp_port(port, ok):
    if ok:
        assert validate(BRIDGE_PARAMETERS, {"port": port})["port"] == port
    else:
        with pytest.raises(ParameterError, match="'port'"):
            validate(BRIDGE_PARAMETERS, {"port": port})


def test_each_parameter_says_what_it_is_where_ros2_param_describe_and_the_reference_show_it():
    assert {p.name: p.description for p in BRIDGE_PARAMETERS} == {
        "host": "address to listen on", "port": "TCP port to listen on", "topics": "comma-separated topics to serve"}
