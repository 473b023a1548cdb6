"""flex1's report reads a recording as the stack writes it: the twin's run written to an MCAP bag here, read back
through arm_analysis.load, gives the step metrics of the twin's own arrays."""
import json
import math

import numpy as np
import pytest

pytest.importorskip("mcap")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

from arm_analysis import load, report_writer  # noqa: E402
from arm_analysis.step_metrics import held_rms, step_metrics  # noqa: E402
from arm_common.cdr import encode_joint_state  # noqa: E402
from arm_flex1 import report  # noqa: E402
from arm_flex1.controller import controller_from_config  # noqa: E402
from arm_flex1.model import JOINT_NAMES, MOTOR_NAMES  # noqa: E402
from arm_flex1.plant import plant_from_config  # noqa: E402
from arm_flex1.system import SYSTEM  # noqa: E402
from arm_recording import message_definitions as md  # noqa: E402
from arm_recording.bag_writer import BagWriter, qos_profiles_yaml  # noqa: E402

STORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
SETTINGS = {"setpoint": 0.8, "duration": 1.0}
TOPICS = {"/joint_states": "sensor_msgs/msg/JointState", "/arm/motor_current": "sensor_msgs/msg/JointState",
          "/arm/controller_design": "std_msgs/msg/String"}


def write_twin_bag(bag_dir):
    """The twin's states and currents as the sim and the driver publish them; the driver also answers the last state
    (never applied), and the sim re-sends state 10 (a copy)."""
    nodes = SYSTEM.resolve(SETTINGS)
    run = SYSTEM.load("twin")(nodes)
    cfg = {n.name: n.params for n in nodes}
    plant = plant_from_config(cfg["sim"])
    _, design = controller_from_config(cfg["flex1_controller"])
    try:
        writer = BagWriter(bag_dir, storage_chunk_size=4096)
        for topic, type_name in TOPICS.items():
            writer.add_topic(topic, type_name, qos_profiles_yaml())
    except md.DefinitionNotFoundError as err:
        pytest.skip(f"no ROS message definitions here: {err}")
    info = {"scenario": "flex1-step", "system": "flex1", "settings": SETTINGS, "window": [0.0, math.inf],
            "nodes": cfg}
    writer.add_metadata("arm_run", {k: json.dumps(v) for k, v in info.items()})
    text = STORE.serialize_cdr(STORE.types["std_msgs/msg/String"](data=json.dumps(design)), "std_msgs/msg/String")
    writer.write("/arm/controller_design", bytes(text), 1, 1)
    currents = np.append(run.current[:, 0], design["i_star"])
    for k, x in enumerate(run.x):
        t_ns, log = int(round(run.t[k] * 1e9)), 10 + 3 * k
        position, velocity, effort = plant.measure(x, run.current[k - 1] if k else np.zeros(1))
        state = encode_joint_state(t_ns, JOINT_NAMES, position, velocity, effort)
        for copy in range(2 if k == 10 else 1):
            writer.write("/joint_states", state, log + copy, log + copy)
        writer.write("/arm/motor_current", encode_joint_state(t_ns, MOTOR_NAMES, effort=[currents[k]]), log + 2,
                     log + 2)
    writer.close()
    return run, design


def test_the_report_of_a_recording_is_the_step_response_of_its_arrays(tmp_path):
    run, design = write_twin_bag(tmp_path / "run")
    rep = report.report_of(load(tmp_path / "run"))
    expected = step_metrics(run.t, run.x[:, 0], target=0.8)
    step = rep["step"]
    assert step["overshoot_pct"] == expected.overshoot_pct
    # The report's times are the stamps [ns] / 1e9, the twin's k·Ts: equal to the last bits only.
    assert step["rise_s"] == pytest.approx(expected.rise_time, rel=1e-12)
    assert step["settling_s"] == pytest.approx(expected.settling_time, rel=1e-12)
    assert step["final_error_rad"] == run.x[-1, 0] - 0.8
    assert step["peak_current_a"] == np.max(np.abs(run.current))
    assert step["rms_current_a"] == pytest.approx(held_rms(run.t, np.append(run.current[:, 0], 0.0)), rel=1e-12)
    assert step["final_current_a"] == run.current[-1, 0] and step["i_star_a"] == design["i_star"]
    assert rep["peak_twist_rad"] == np.max(np.abs(run.x[:, 0] - run.x[:, 2]))
    assert rep["design"]["K"] == design["K"] and rep["samples"] == len(run.t)
    text = report.markdown(rep)
    assert "| overshoot % |" in text and f"{step['peak_current_a']:.4g}" in text


def test_the_report_is_written_as_strict_json(tmp_path):
    write_twin_bag(tmp_path / "run")
    rep = report.analyse_recording(tmp_path / "run", window=(0.0, 0.05), plots=True, out=tmp_path / "out")
    assert math.isnan(rep["step"]["settling_s"])          # not settled 50 ms in: null in the file, NaN read back
    assert math.isnan(report_writer.read(tmp_path / "out")["step"]["settling_s"])
    assert "NaN" not in (tmp_path / "out" / "report.json").read_text()
    assert (tmp_path / "out" / "step.png").stat().st_size > 0
