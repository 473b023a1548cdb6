"""Foxglove without a server: the launch settings are checked before anything starts, and the layout in the
repository is the one the code generates, naming only recorded topics."""
import json
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
LAYOUT = REPO / "docs" / "foxglove" / "flex2.json"


def test_the_layout_file_is_current():
    pytest.importorskip("foxglove.layouts")
    from arm_bringup.foxglove_layout import layout_json
    assert LAYOUT.read_text() == layout_json(), \
        "stale: python -m arm_bringup.foxglove_layout docs/foxglove/flex2.json"


def test_the_layout_shows_the_markers_e1_to_e8_and_the_currents_of_recorded_topics():
    from arm_models.flex2.model import JOINT_NAMES, MOTOR_NAMES
    from arm_recording.parameters import RUN_TOPICS
    text = LAYOUT.read_text()
    layout = json.loads(text)
    assert layout["version"] == 1
    assert '"/arm/markers"' in text
    labels = re.findall(r'"label":"(e\d) ', text)
    assert sorted(labels, key=lambda e: int(e[1:])) == [f"e{i}" for i in range(1, 9)]
    for topic, field, index in re.findall(r'"value":"(/[^".]+)\.(\w+)\[(\d+)\]"', text):
        assert topic in RUN_TOPICS, topic
        width = len(MOTOR_NAMES) if topic == "/arm/applied_current" else len(JOINT_NAMES)
        assert int(index) < width, (topic, field, index)


def test_the_foxglove_settings_are_checked_before_anything_starts():
    from arm_bringup.foxglove_settings import bridge_spec
    from arm_common.parameters import ParameterError
    assert bridge_spec({}) is None and bridge_spec({"foxglove": False, "foxglove_port": 9000}) is None
    spec = bridge_spec({"foxglove": True, "foxglove_port": 9000})
    assert (spec.executable, spec.params["host"], spec.params["port"]) == ("foxglove_bridge", "127.0.0.1", 9000)
    for bad in ({"foxglove": "maybe"}, {"foxglove": True, "foxglove_port": 0},
                {"foxglove": True, "foxglove_port": 70000}):
        with pytest.raises(ParameterError):
            bridge_spec(bad)
