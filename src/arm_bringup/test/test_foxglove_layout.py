"""The Foxglove layout of flex2's runs as the code writes it (arm_bringup.foxglove_layout): the arm in 3D, the
errors e1 … e8 and the motor currents, naming only recorded topics and indices that exist."""
import json
import re
import subprocess
import sys

import pytest

from arm_flex2.model import JOINT_NAMES, MOTOR_NAMES
from arm_recording.parameters import RUN_TOPICS

pytest.importorskip("foxglove.layouts")
from arm_bringup import foxglove_layout  # noqa: E402 - after the skip: it needs foxglove-sdk's layouts


@pytest.fixture(scope="module")
def text() -> str:
    return foxglove_layout.layout_json()


def test_the_series_are_flex2s_errors_in_state_order_and_its_currents():
    # e1 … e8: per joint (link1, link2, motor1, motor2) its position error, then its velocity error.
    assert foxglove_layout.POSITION_ERRORS == [
        ("e1 link1", "/arm/tracking_error.position[0]"), ("e3 link2", "/arm/tracking_error.position[1]"),
        ("e5 motor1", "/arm/tracking_error.position[2]"), ("e7 motor2", "/arm/tracking_error.position[3]")]
    assert foxglove_layout.VELOCITY_ERRORS == [
        ("e2 link1 rate", "/arm/tracking_error.velocity[0]"), ("e4 link2 rate", "/arm/tracking_error.velocity[1]"),
        ("e6 motor1 rate", "/arm/tracking_error.velocity[2]"), ("e8 motor2 rate", "/arm/tracking_error.velocity[3]")]
    assert foxglove_layout.CURRENTS == [("motor1 [A]", "/arm/applied_current.effort[0]"),
                                        ("motor2 [A]", "/arm/applied_current.effort[1]")]


def test_the_layout_shows_the_markers_e1_to_e8_and_the_currents_of_recorded_topics(text):
    layout = json.loads(text)
    assert layout["version"] == 1 and text.endswith("}\n")
    assert '"/arm/markers"' in text
    labels = re.findall(r'"label":"(e\d) ', text)
    assert sorted(labels, key=lambda e: int(e[1:])) == [f"e{i}" for i in range(1, 9)]
    values = re.findall(r'"value":"(/[^".]+)\.(\w+)\[(\d+)\]"', text)
    assert len(values) == 10
    for topic, field, index in values:
        assert topic in RUN_TOPICS, topic
        width = len(MOTOR_NAMES) if topic == "/arm/applied_current" else len(JOINT_NAMES)
        assert int(index) < width, (topic, field, index)


def test_the_panels_are_titled_and_the_plots_synced_on_the_time_received(text):
    for title in ("flex2 (grey: the arm; green: the reference)", "position errors e1 e3 e5 e7 [rad]",
                  "velocity errors e2 e4 e6 e8 [rad/s]", "motor currents [A]"):
        assert f'"title":"{title}"' in text, title
    assert text.count('"timestampMethod":"receiveTime"') == 10 and text.count('"isSynced":true') == 3
    assert '"fixedFrame":"world"' in text and '"followTf":"world"' in text


def test_the_module_run_as_a_script_writes_the_file(tmp_path):
    out = tmp_path / "flex2.json"
    subprocess.run([sys.executable, "-m", "arm_bringup.foxglove_layout", str(out)], check=True, timeout=120)
    assert out.read_text() == foxglove_layout.layout_json()


def plot(title, series):
    return {"type": "panel", "panelType": "Plot", "title": title, "version": 1, "config": {
        "paths": [{"enabled": True, "label": label, "value": value, "timestampMethod": "receiveTime"}
                  for label, value in series],
        "showLegend": True, "legendDisplay": "floating", "isSynced": True, "xAxisVal": "timestamp"}}


def test_the_arm_beside_three_plots_one_above_the_other(text):
    arm = {"type": "panel", "panelType": "ThreeDee", "title": "flex2 (grey: the arm; green: the reference)",
           "version": 1, "config": {"topics": {"/arm/markers": {"visible": True}}, "followTf": "world",
                                    "fixedFrame": "world"}}
    plots = {"type": "split", "direction": "column", "items": [
        {"proportion": 1, "content": plot("position errors e1 e3 e5 e7 [rad]", foxglove_layout.POSITION_ERRORS)},
        {"proportion": 1, "content": plot("velocity errors e2 e4 e6 e8 [rad/s]", foxglove_layout.VELOCITY_ERRORS)},
        {"proportion": 1, "content": plot("motor currents [A]", foxglove_layout.CURRENTS)}]}
    assert json.loads(text) == {"version": 1, "content": {"type": "split", "direction": "row", "items": [
        {"proportion": 1, "content": arm}, {"proportion": 1, "content": plots}]}}


# --- an arm from its URDF --------------------------------------------------------------------------------------

def test_the_urdf_layout_shows_the_sims_markers_beside_foxgloves_drawing_of_the_urdf():
    text = foxglove_layout.layout_json("urdf")
    assert text.endswith("}\n")
    markers = {"type": "panel", "panelType": "ThreeDee", "version": 1,
               "title": "the sim's markers (the URDF's shapes; green: the reference)",
               "config": {"topics": {"/arm/markers": {"visible": True}}, "followTf": "world", "fixedFrame": "world"}}
    # No frame named: the arm's root link is the file's, and Foxglove follows the root of what it draws.
    urdf = {"type": "panel", "panelType": "ThreeDee", "version": 1, "title": "/robot_description, moved by /joint_states",
            "config": {"topics": {"/robot_description": {"visible": True, "controlMode": "jointStates",
                                                         "jointStatesTopic": "/joint_states", "displayMode": "visual"}}}}
    assert json.loads(text) == {"version": 1, "content": {"type": "split", "direction": "row", "items": [
        {"proportion": 1, "content": markers}, {"proportion": 1, "content": urdf}]}}
    for topic in re.findall(r'"(/[a-z_/]+)"', text):
        assert topic in RUN_TOPICS, topic                  # what a run publishes and records


def test_the_script_writes_the_layout_its_file_names_and_refuses_another_name(tmp_path):
    out = tmp_path / "urdf.json"
    subprocess.run([sys.executable, "-m", "arm_bringup.foxglove_layout", str(out)], check=True, timeout=120)
    assert out.read_text() == foxglove_layout.layout_json("urdf")
    assert foxglove_layout.layout_json() == foxglove_layout.layout_json("flex2")
    bad = subprocess.run([sys.executable, "-m", "arm_bringup.foxglove_layout", str(tmp_path / "mine.json")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and not (tmp_path / "mine.json").exists()
    assert bad.stderr == "foxglove_layout: the file's name 'mine.json' names no layout: allowed flex2.json, " \
                         "urdf.json\n"
