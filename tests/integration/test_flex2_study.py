"""The study's tables come from the recordings; analysis works on a bag without our metadata;
composed and distributed runs give identical numbers."""
import json
import shutil

import numpy as np

from arm_flex2.analysis import load_recording
from arm_flex2.report import analyse_recording
from arm_flex2.studies.thesis import study_tables

from stack_helpers import arm

SHORT = ["--set", "duration=0.3", "--no-plots"]


def rewrite_bag(src, dst, keep_metadata=True, edit=None):
    """Copy a recording message by message into a new bag; `edit(topic, msg)` may change decoded messages
    (re-serialised with rosbags' CDR serialiser); without metadata it looks like a foreign recording."""
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_typestore
    from arm_recording.bag_writer import BagWriter
    store = get_typestore(Stores.ROS2_JAZZY)
    with open(next(src.glob("*.mcap")), "rb") as f, BagWriter(dst) as writer:
        reader = make_reader(f)
        summary = reader.get_summary()
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            writer.add_topic(channel.topic, schema.name, channel.metadata["offered_qos_profiles"])
        if keep_metadata:
            for record in reader.iter_metadata():
                if record.name == "arm_run":
                    writer.add_metadata(record.name, dict(record.metadata))
        for schema, channel, message in reader.iter_messages():
            data = message.data
            if edit is not None:
                msg = store.deserialize_cdr(data, schema.name)
                if edit(channel.topic, msg):
                    data = store.serialize_cdr(msg, schema.name)
            writer.write(channel.topic, bytes(data), message.log_time, message.publish_time)


def test_composed_and_distributed_runs_record_identical_states_and_report_identical_numbers(bags):
    for name, compose in (("dist", "false"), ("comp", "true")):
        arm("run", "flex2-rotating", "--set", "controller=pid_ff", "--set", f"compose={compose}", *SHORT,
            "--out", str(bags / name))
    # Every recorded state, reference and effort, bit for bit (not only the window's extremes).
    rec_a, rec_b = load_recording(bags / "dist"), load_recording(bags / "comp")
    assert len(rec_a.t) == len(rec_b.t) == 301
    for field in ("t", "x", "x_ref", "motor_torque"):
        assert np.array_equal(getattr(rec_a, field), getattr(rec_b, field)), field
    a = json.loads((bags / "dist" / "report.json").read_text())
    b = json.loads((bags / "comp" / "report.json").read_text())
    # Every number of the report but the wall clock's, the re-send counts a loaded machine varies, and the setting
    # that differs by design.
    varying = {"wall_s", "steps_per_s", "counts", "settings"}
    assert set(a) == set(b)
    assert {k: v for k, v in a.items() if k not in varying} == {k: v for k, v in b.items() if k not in varying}
    assert {k: v for k, v in a["settings"].items() if k != "compose"} == {
        k: v for k, v in b["settings"].items() if k != "compose"}
    assert {p.stem for p in (bags / "comp" / "run" / "logs").iterdir()} == {"composed"}
    assert set(json.loads((bags / "comp" / "run" / "pids.json").read_text())) == {"composed"}


def test_tables_change_when_a_recording_changes(bags):
    arm("run", "flex2-point", "--set", "controller=pd", "--set", "compose=true", *SHORT, "--out", str(bags / "pd"))
    arm("run", "flex2-point", "--set", "controller=pd_ff", "--set", "compose=true", *SHORT,
        "--out", str(bags / "pdff"))
    before = study_tables({"pd": analyse_recording(bags / "pd", plots=False),
                           "pdff": analyse_recording(bags / "pdff", plots=False)})

    def shift_link1(topic, msg):
        if topic != "/joint_states":
            return False
        position = msg.position.copy()      # rosbags hands out read-only views of the buffer
        position[0] += 0.01
        msg.position = position
        return True
    rewrite_bag(bags / "pd", bags / "pd_edited", edit=shift_link1)
    after = study_tables({"pd": analyse_recording(bags / "pd_edited", plots=False),
                          "pdff": analyse_recording(bags / "pdff", plots=False)})
    cell_b, cell_a = before["published"]["point"], after["published"]["point"]
    assert cell_a["errors"]["pd"]["e3"] == cell_b["errors"]["pd"]["e3"]
    assert cell_a["errors"]["pd"]["e1"] != cell_b["errors"]["pd"]["e1"]
    assert cell_a["reduction"]["pd_ff"]["e1"] != cell_b["reduction"]["pd_ff"]["e1"]


def test_analyze_reads_a_bag_without_our_metadata_like_ros2_bag_record(bags):
    arm("run", "flex2-point", "--set", "controller=pd", "--set", "compose=true", *SHORT, "--out", str(bags / "ours"))
    rewrite_bag(bags / "ours", bags / "foreign", keep_metadata=False)
    proc = arm("analyze", str(bags / "foreign"), "--json", "--no-plots")
    report = json.loads(proc.stdout)
    ours = json.loads((bags / "ours" / "report.json").read_text())
    # Without our metadata record the run still describes itself (/arm/run_description, copied like any
    # topic): the same scenario, window and errors as the run's own report.
    assert report["scenario"] == ours["scenario"] == "flex2-point"
    assert report["window"] == ours["window"] and report["errors"] == ours["errors"]
    bare = bags / "bare.mcap"
    shutil.copy(next((bags / "foreign").glob("*.mcap")), bare)
    assert json.loads(arm("analyze", str(bare), "--json", "--no-plots").stdout)["errors"] == report["errors"]


def test_run_with_the_live_view(bags):
    proc = arm("run", "flex2-point", "--set", "controller=pd", "--set", "compose=true", *SHORT, "--watch",
               "--out", str(bags / "watched"))
    assert "arm watch" in proc.stderr and "error (x - ref)" in proc.stderr and "motor2" in proc.stderr
    assert json.loads((bags / "watched" / "report.json").read_text())["steps"] == 300
