"""The one loader (arm_analysis.load): a bag written here with known values reads back as those values, paired
by stamp, first copy of each stamp, from a bag directory, a bare .mcap and a file cut short."""
import json
import math

import numpy as np
import pytest

pytest.importorskip("mcap")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

from arm_analysis import load  # noqa: E402
from arm_analysis.load import NotAnalysable  # noqa: E402
from arm_analysis.flex2.analysis import Flex2Recording, analyse  # noqa: E402
from arm_analysis.flex2.report import report_of  # noqa: E402
from arm_analysis.report_writer import dumps  # noqa: E402
from arm_common.cdr import encode_clock, encode_joint_state, encode_trajectory  # noqa: E402
from arm_recording import message_definitions as md  # noqa: E402
from arm_recording.bag_writer import BagWriter, qos_profiles_yaml  # noqa: E402

STORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
JOINTS = ("link1", "link2", "motor1", "motor2")
MOTORS = ("motor1", "motor2")
N = 40
TS_NS = 1_000_000
TOPICS = {"/joint_states": "sensor_msgs/msg/JointState", "/arm/reference": "trajectory_msgs/msg/JointTrajectory",
          "/arm/motor_current": "sensor_msgs/msg/JointState", "/clock": "rosgraph_msgs/msg/Clock",
          "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray", "/arm/controller_design": "std_msgs/msg/String",
          "/arm/drive": "sensor_msgs/msg/JointState"}
RUN_INFO = {"scenario": "flex2-point", "system": "flex2", "window": [0.01, 0.03],
            "settings": {"controller": "pd", "reference": "point", "variant": "published", "k_t": 0.8, "Ts": 0.001},
            "nodes": {"sim": {"Ts": 0.001, "k_t": 0.8}}}
DESIGN = {"gains": "published", "K": [[1.0, 2.0]]}


def _diagnostics(t_ns, name, message, values):
    t = STORE.types
    stamp = t["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    status = t["diagnostic_msgs/msg/DiagnosticStatus"](
        level=0, name=name, message=message, hardware_id="",
        values=[t["diagnostic_msgs/msg/KeyValue"](key=k, value=v) for k, v in values.items()])
    msg = t["diagnostic_msgs/msg/DiagnosticArray"](header=t["std_msgs/msg/Header"](stamp=stamp, frame_id=""),
                                                   status=[status])
    return bytes(STORE.serialize_cdr(msg, "diagnostic_msgs/msg/DiagnosticArray"))


def _string(text):
    return bytes(STORE.serialize_cdr(STORE.types["std_msgs/msg/String"](data=text), "std_msgs/msg/String"))


def expected():
    """The values written: state rows k = 0..N-1; the reference lacks stamp 0; copies of stamp 5 differ."""
    k = np.arange(N)
    pos = np.column_stack([0.01 * k * (j + 1) for j in range(4)])
    return {"t_ns": k * TS_NS, "position": pos, "velocity": 10 * pos, "effort": np.column_stack(
        [np.zeros(N), np.zeros(N), 800.0 + k, 400.0 - k]), "x_ref": np.tile([1.0, 0, 1.5, 0, 1.0, 0, 1.5, 0], (N, 1))}


def write_bag(bag_dir, metadata=True):
    e = expected()
    try:
        writer = BagWriter(bag_dir, storage_chunk_size=4096)
        for topic, type_name in TOPICS.items():
            writer.add_topic(topic, type_name, qos_profiles_yaml())
    except md.DefinitionNotFoundError as err:
        pytest.skip(f"no ROS message definitions here: {err}")
    log = 10**9
    if metadata:
        writer.add_metadata("arm_run", {key: json.dumps(value) for key, value in RUN_INFO.items()})
    writer.write("/arm/controller_design", _string(json.dumps(DESIGN)), log, log)
    for k in range(N):
        t_ns = int(e["t_ns"][k])
        log += 1000
        writer.write("/clock", encode_clock(t_ns), log, log)
        state = encode_joint_state(t_ns, JOINTS, e["position"][k], e["velocity"][k], e["effort"][k])
        writer.write("/joint_states", state, log, log)
        if k == 5:   # a re-sent state with other values: the first copy is the one the stack used
            writer.write("/joint_states", encode_joint_state(t_ns, JOINTS, -e["position"][k], e["velocity"][k],
                                                             e["effort"][k]), log + 1, log + 1)
        if k > 0:
            x_ref = e["x_ref"][k]
            writer.write("/arm/reference", encode_trajectory(t_ns, JOINTS, x_ref[0::2], x_ref[1::2]), log, log)
        names = [f"current/{m}" for m in MOTORS] + (["watchdog/lqr_pid"] if k == N - 1 else [])
        writer.write("/arm/motor_current", encode_joint_state(t_ns, names, effort=[k, -k] + [1.0] * (k == N - 1)),
                     log, log)
    writer.write("/diagnostics", _diagnostics(log, "sim", "run complete", {"steps": str(N - 1), "stale": "2"}),
                 log, log)
    writer.close()
    return bag_dir


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return write_bag(tmp_path_factory.mktemp("load") / "run")


def test_per_step_topics_are_arrays_by_stamp_first_copy_kept(bag):
    rec, e = load(bag), expected()
    assert rec.system == "flex2" and rec.scenario == "flex2-point" and rec.settings["k_t"] == 0.8
    assert rec.window == (0.01, 0.03) and rec.node("sim")["Ts"] == 0.001 and rec.design == DESIGN
    js = rec.joint_states
    assert js.names == JOINTS and js.duplicates == 1 and len(js) == N
    assert np.array_equal(js.stamps_ns, e["t_ns"]) and np.array_equal(rec.t, e["t_ns"] / 1e9)
    assert np.array_equal(js.position, e["position"])      # stamp 5's second copy (negated) is dropped
    assert np.array_equal(js.columns("effort", MOTORS), e["effort"][:, 2:])
    assert np.array_equal(rec.reference.stamps_ns, e["t_ns"][1:])
    assert np.array_equal(rec.reference.positions, e["x_ref"][1:, 0::2])
    assert np.array_equal(rec.topic("/clock").stamps_ns, e["t_ns"])
    assert rec.topics["/joint_states"] == N + 1 and rec.topics["/arm/drive"] == 0 and not rec.has("/arm/drive")
    assert len(rec.topic("/arm/drive")) == 0


def test_a_message_with_other_names_adds_columns(bag):
    current = load(bag).topic("/arm/motor_current")
    assert current.names == ("current/motor1", "current/motor2", "watchdog/lqr_pid")
    assert np.array_equal(current.effort[:, :2], np.column_stack([np.arange(N), -np.arange(N)]))
    assert np.isnan(current.effort[:-1, 2]).all() and current.effort[-1, 2] == 1.0


def test_pairing_keeps_the_stamps_every_topic_has(bag):
    rec, e = load(bag), expected()
    stamps, (states, ref) = rec.paired("/joint_states", "/arm/reference")
    assert np.array_equal(stamps, e["t_ns"][1:])
    assert np.array_equal(states.position, e["position"][1:]) and np.array_equal(ref.positions, e["x_ref"][1:, 0::2])
    at = rec.reference.at([0, TS_NS, 99 * TS_NS])         # rows where a topic has none are NaN
    assert np.isnan(at.positions[[0, 2]]).all() and np.array_equal(at.positions[1], e["x_ref"][1, 0::2])
    assert list(rec.reference.has([0, TS_NS])) == [False, True]


def test_metadata_diagnostics_and_errors(bag):
    rec = load(bag)
    assert rec.status("sim") == {"steps": str(N - 1), "stale": "2"} and rec.status_message("sim") == "run complete"
    assert rec.status("current_driver") == {} and not rec.truncated
    with pytest.raises(NotAnalysable, match="/no/such") as err:
        rec.topic("/no/such")
    assert err.value.exit_code == 2          # the `arm` command's bad input: one line, no traceback
    with pytest.raises(AttributeError, match="no field 'accelerations'"):
        rec.joint_states.accelerations
    with pytest.raises(ValueError, match=r"joints \['link3'\] missing from /joint_states"):
        rec.joint_states.columns("position", ["link3"])
    text = repr(rec)
    assert "flex2 flex2-point" in text and "/joint_states (41)" in text


def test_bare_mcap_reads_the_same(bag):
    a, b = load(bag), load(next(bag.glob("*.mcap")))
    assert a.run_info == b.run_info and a.design == b.design
    for topic in ("/joint_states", "/arm/reference", "/arm/motor_current"):
        for field, values in a.topic(topic).fields.items():
            assert np.array_equal(values, b.topic(topic).fields[field], equal_nan=True)


def test_a_recording_cut_short_reads_its_complete_part(bag, tmp_path):
    data = next(bag.glob("*.mcap")).read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) // 2])
    rec, e = load(cut), expected()
    assert rec.truncated and "cut.mcap" in rec.truncation_reason
    n = len(rec.joint_states)
    assert 0 < n < N and np.array_equal(rec.joint_states.position, e["position"][:n])


def test_a_foreign_recording_is_told_by_its_joint_names(tmp_path):
    rec = load(write_bag(tmp_path / "foreign", metadata=False))
    assert rec.run_info == {} and rec.scenario == "unknown" and rec.window is None
    assert rec.system == "flex2"        # link1, link2, motor1, motor2: flex2's joints
    assert "no arm_run metadata" in repr(rec)


def test_report_of_a_loaded_recording_is_the_systems_report(bag):
    """rec.report() is the flex2 analysis of the arrays written, paired by stamp; nothing is written."""
    rec, e = load(bag), expected()
    x = np.empty((N, 8))
    x[:, 0::2], x[:, 1::2] = e["position"], e["velocity"]
    direct = Flex2Recording(e["t_ns"][1:] / 1e9, x[1:], e["x_ref"][1:], e["effort"][1:, 2:], RUN_INFO,
                            rec.diagnostics, DESIGN, False, "", 1)
    report = rec.report()
    assert dumps(report) == dumps(report_of(rec)) and report["errors"] == analyse(direct)["errors"]
    assert report["window"] == [0.01, 0.03] and report["counts"]["duplicate_states"] == 1
    assert report["counts"]["stale"] == 2 and report["steps"] == N - 1
    assert not (bag / "report.json").exists()
    assert not any(math.isnan(v["signed"]) for v in report["errors"].values())
    assert math.isnan(report["wall_s"])      # the sim's status here reports no wall time


def test_write_report_writes_into_the_folder_it_is_given(bag, tmp_path):
    out = tmp_path / "analysis"
    report = load(bag).write_report(out, plots=False)
    assert json.loads((out / "report.json").read_text())["errors"] == report["errors"]
    assert (out / "report.md").read_text().startswith("# flex2-point: pd")
    assert not (bag / "report.json").exists()
