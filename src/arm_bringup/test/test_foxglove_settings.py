"""The `foxglove` launch settings, checked before anything starts: no bridge unless asked for, its host and port
validated into the bridge node's parameters (arm_bringup.foxglove_settings)."""
import pytest

from arm_bringup.foxglove_bridge_parameters import BRIDGE_PARAMETERS
from arm_bringup.foxglove_settings import FOXGLOVE_SETTINGS, SETTING_NAMES, bridge_spec
from arm_common.parameters import ParameterError


def test_the_settings_are_off_on_loopback_at_foxgloves_port_by_default():
    assert SETTING_NAMES == ("foxglove", "foxglove_host", "foxglove_port")
    assert {p.name: p.default for p in FOXGLOVE_SETTINGS} == {"foxglove": False, "foxglove_host": "127.0.0.1",
                                                              "foxglove_port": 8765}


def test_the_foxglove_settings_are_checked_before_anything_starts():
    assert bridge_spec({}) is None and bridge_spec({"foxglove": False, "foxglove_port": 9000}) is None
    spec = bridge_spec({"foxglove": True, "foxglove_port": 9000})
    assert (spec.executable, spec.params["host"], spec.params["port"]) == ("foxglove_bridge", "127.0.0.1", 9000)
    for bad in ({"foxglove": "maybe"}, {"foxglove": True, "foxglove_port": 0},
                {"foxglove": True, "foxglove_port": 70000}):
        with pytest.raises(ParameterError):
            bridge_spec(bad)


def test_the_bridge_is_a_node_of_arm_bringup_with_its_own_schema_and_every_topic():
    spec = bridge_spec({"foxglove": True, "foxglove_host": "0.0.0.0", "controller": "pd", "Ts": 0.001})
    assert (spec.package, spec.executable, spec.name) == ("arm_bringup", "foxglove_bridge", "foxglove_bridge")
    assert spec.schema == BRIDGE_PARAMETERS
    assert spec.params == {"host": "0.0.0.0", "port": 8765, "topics": BRIDGE_PARAMETERS[2].default}


@pytest.mark.parametrize("port, ok", [(0, False), (1, True), (65535, True), (65536, False)])
def test_the_port_is_a_tcp_port(port, ok):
    if ok:
        assert bridge_spec({"foxglove": True, "foxglove_port": port}).params["port"] == port
    else:
        with pytest.raises(ParameterError, match="'foxglove_port'"):
            bridge_spec({"foxglove": True, "foxglove_port": port})


def test_each_setting_says_what_it_does_where_the_reference_shows_it():
    assert {p.name: p.description for p in FOXGLOVE_SETTINGS} == {
        "foxglove": "true: serve the run's topics live to Foxglove (WebSocket, read only)",
        "foxglove_host": "address the Foxglove server listens on (0.0.0.0: every interface; the server only reads, "
                         "but anyone who reaches it sees the run)",
        "foxglove_port": "TCP port of the Foxglove server"}
