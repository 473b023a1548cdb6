"""The one loader (arm_analysis.recording): a bag written here with known values reads back as those values, paired
by stamp, first copy of each stamp, from a bag directory, a bare .mcap and a file cut short."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mcap")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

from arm_analysis import load  # noqa: E402
from arm_analysis.recording import NotAnalysable  # noqa: E402
from arm_analysis.report_writer import dumps  # noqa: E402
from arm_flex2.analysis import Flex2Recording, analyse  # noqa: E402
from arm_flex2.report import report_of  # noqa: E402
from known_bags import DESIGN, JOINTS, MOTORS, N, RUN_INFO, TS_NS, expected, write_bag  # noqa: E402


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
    assert np.array_equal(rec.reference.position, e["x_ref"][1:, 0::2])
    assert np.array_equal(rec.topic("/clock").stamps_ns, e["t_ns"])
    assert rec.topics["/joint_states"] == N + 1 and rec.topics["/arm/drive"] == 0 and not rec.has("/arm/drive")
    assert len(rec.topic("/arm/drive")) == 0


def test_a_time_slice_holds_the_steps_stamped_in_it_and_the_whole_runs_description(bag):
    whole, e = load(bag), expected()
    t = e["t_ns"] / 1e9
    t0, t1 = float(t[3]), float(t[7])
    part = load(bag, t0=t0, t1=t1)
    assert np.array_equal(part.joint_states.stamps_ns, e["t_ns"][3:8])          # both ends kept
    assert np.array_equal(part.joint_states.position, whole.joint_states.position[3:8])
    assert np.array_equal(part.reference.stamps_ns, whole.reference.stamps_ns[2:7])
    assert (part.run_info, part.design, part.diagnostics) == (whole.run_info, whole.design, whole.diagnostics)
    assert np.array_equal(load(bag, t0=t0).t, t[3:]) and np.array_equal(load(bag, t1=t1).t, t[:8])
    assert len(load(bag, t0=10.0).joint_states) == 0


def test_a_message_with_other_names_adds_columns(bag):
    current = load(bag).topic("/arm/motor_current")
    assert current.names == ("current/motor1", "current/motor2", "watchdog/lqr_pid")
    assert np.array_equal(current.effort[:, :2], np.column_stack([np.arange(N), -np.arange(N)]))
    assert np.isnan(current.effort[:-1, 2]).all() and current.effort[-1, 2] == 1.0


def test_pairing_keeps_the_stamps_every_topic_has(bag):
    rec, e = load(bag), expected()
    stamps, (states, ref) = rec.paired("/joint_states", "/arm/reference")
    assert np.array_equal(stamps, e["t_ns"][1:])
    assert np.array_equal(states.position, e["position"][1:]) and np.array_equal(ref.position, e["x_ref"][1:, 0::2])
    at = rec.reference.at([0, TS_NS, 99 * TS_NS])         # rows where a topic has none are NaN
    assert np.isnan(at.position[[0, 2]]).all() and np.array_equal(at.position[1], e["x_ref"][1, 0::2])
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
    with pytest.raises(NotAnalysable, match="/joint_states has no field 'positions' .*fields: position, velocity"):
        rec.joint_states.columns("positions", ["link1"])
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


# -- the pieces of the loader, one by one ---------------------------------------------------------------------
from arm_analysis.recording import (Recording, Series, as_recording, last_status_values,  # noqa: E402
                                    series_of)
from arm_common import cdr  # noqa: E402
from arm_common import run_description as rd  # noqa: E402
from arm_recording.bag_writer import LOST_RECORD, BagWriter  # noqa: E402
from arm_recording.qos_profiles import qos_profiles_yaml  # noqa: E402
from known_bags import TOPICS, _string  # noqa: E402


def small(stamps, names=("a", "b"), **fields):
    return Series("/x", np.asarray(stamps, dtype=np.int64), tuple(names),
                  {k: np.asarray(v, dtype=float) for k, v in fields.items()})


def test_a_series_by_stamp_at_other_stamps_and_its_errors():
    s = small([10, 20, 30], position=[[1, 2], [3, 4], [5, 6]], velocity=[[0, 0], [1, 1], [2, 2]])
    assert len(s) == 3 and s.t.tolist() == [1e-8, 2e-8, 3e-8]
    assert s.position is s.fields["position"]
    with pytest.raises(AttributeError, match=r"^/x has no field 'effort' \(fields: position, velocity\)$"):
        s.effort
    with pytest.raises(AttributeError):
        s.__deepcopy_hook__
    assert s.columns("position", ["b", "a"]).tolist() == [[2, 1], [4, 3], [6, 5]]
    with pytest.raises(NotAnalysable, match=r"^the state has no field 'effort' \(fields: position, velocity\)$"):
        s.columns("effort", ["a"], what="the state")
    with pytest.raises(NotAnalysable, match=r"^joints \['c'\] missing from the state \(names: \['a', 'b'\]\)$"):
        s.columns("position", ["a", "c"], what="the state")
    at = s.at([30, 15, 10, 40])
    assert at.stamps_ns.tolist() == [30, 15, 10, 40] and at.names == s.names and at.topic == "/x"
    assert np.array_equal(at.position, [[5, 6], [np.nan, np.nan], [1, 2], [np.nan, np.nan]], equal_nan=True)
    assert s.has([10, 11, 30]).tolist() == [True, False, True]
    empty = small([], position=np.zeros((0, 2)))
    assert np.isnan(empty.at([5]).position).all() and empty.has([5]).tolist() == [False]


def test_a_series_says_what_it_holds():
    s = Series("/x", np.array([1_000_000_000, 2_500_000_000]), ("a",), {"position": np.zeros((2, 1))},
               duplicates=2, malformed=1)
    assert repr(s) == ("Series(/x: 2 stamps, 1–2.5 s, 2 duplicates dropped, 1 malformed left out; names ['a']; "
                       "fields ['position'])")
    assert repr(small([], position=np.zeros((0, 2)))) == "Series(/x: 0 stamps; names ['a', 'b']; fields ['position'])"
    assert s.at([1_000_000_000]).duplicates == 2 and s.at([1_000_000_000]).malformed == 1


def test_only_per_step_topics_are_series_and_their_malformed_messages_are_left_out():
    with pytest.raises(NotAnalysable, match=r"^/arm/controller_design \(std_msgs/msg/String\) is not a per-step "
                                            "topic; the loader reads sensor_msgs/msg/JointState, "
                                            "trajectory_msgs/msg/JointTrajectory, rosgraph_msgs/msg/Clock$"):
        series_of("/arm/controller_design", "std_msgs/msg/String", [])
    with pytest.raises(NotAnalysable, match=r"^/y \(unknown type\) is not a per-step topic"):
        series_of("/y", "", [])
    clocks = [cdr.encode_clock(t) for t in (3, 1, 3, 2)] + [b"\x00\x01\x00\x00\x05"]
    s = series_of("/clock", "rosgraph_msgs/msg/Clock", clocks)
    assert s.stamps_ns.tolist() == [1, 2, 3] and (s.duplicates, s.malformed) == (1, 1) and s.fields == {}
    states = [cdr.encode_joint_state(t, ("q",), [float(t)]) for t in (1, 2)] + [b"junk" * 10]
    s = series_of("/joint_states", "sensor_msgs/msg/JointState", states)
    assert s.position.tolist() == [[1.0], [2.0]] and s.malformed == 1 and set(s.fields) == {
        "position", "velocity", "effort"}
    ref = series_of("/arm/reference", "trajectory_msgs/msg/JointTrajectory",
                    [cdr.encode_trajectory(5, ("q",), [1.0], [2.0])])
    assert list(ref.fields) == ["position", "velocity", "acceleration", "effort"] and ref.velocity.tolist() == [[2.0]]
    none = series_of("/clock", "rosgraph_msgs/msg/Clock", [])
    assert len(none) == 0 and none.names == ()


def test_the_last_status_of_a_name_is_the_one_that_counts():
    diagnostics = [{"name": "sim", "message": "a", "values": {"k": "1"}},
                   {"name": "driver", "message": "b", "values": {"k": "2"}},
                   {"name": "sim", "message": "c", "values": {"k": "3"}}]
    assert last_status_values(diagnostics, "sim") == {"k": "3"} and last_status_values(diagnostics, "x") == {}
    rec = Recording(Path("/r"), diagnostics=diagnostics)
    assert rec.status("driver") == {"k": "2"} and rec.status_message("sim") == "c" and rec.status_message("x") == ""


def test_the_runs_metadata_and_its_defaults():
    rec = Recording(Path("/r"), run_info={"scenario": "s", "settings": {"a": 1}, "window": [1, 2],
                                          "parameter_changes": [{"t": 1.0}], "nodes": {"sim": {"Ts": 0.01}}})
    assert (rec.scenario, rec.settings, rec.window, rec.parameter_changes) == ("s", {"a": 1}, (1, 2), [{"t": 1.0}])
    assert rec.node("sim") == {"Ts": 0.01} and rec.node("other") == {}
    bare = Recording(Path("/r"))
    assert (bare.scenario, bare.settings, bare.window, bare.parameter_changes, bare.node("sim")) == (
        "unknown", {}, None, [], {})
    with pytest.raises(NotAnalysable, match=r"^/r was made by system 'elsewhere', which is not installed here; "
                                            r"pass --system \(flex1, flex2, rpp, rrr, urdf\)$"):
        Recording(Path("/r"), run_info={"system": "elsewhere"}).system
    with pytest.raises(NotAnalysable, match=r"^cannot tell the system of /r \(no arm_run metadata, and its joint "
                                            r"names match no single installed system\); pass --system"):
        bare.system
    odd = Recording(Path("/r"), raw={"/joint_states": [cdr.encode_joint_state(0, ("elbow",), [0.0])]},
                    topic_types={"/joint_states": "sensor_msgs/msg/JointState"})
    with pytest.raises(NotAnalysable, match="cannot tell the system"):
        odd.system
    assert as_recording(rec) is rec


def test_topics_counts_pairing_and_what_is_missing():
    raw = {"/a": [cdr.encode_joint_state(t, ("q",), [t]) for t in (1, 2, 2, 3)],
           "/b": [cdr.encode_joint_state(t, ("q",), [10 * t]) for t in (2, 3, 4)], "/c": []}
    types = dict.fromkeys(raw, "sensor_msgs/msg/JointState")
    rec = Recording(Path("/r"), raw=raw, topic_types=types)
    assert rec.topics == {"/a": 4, "/b": 3, "/c": 0} and rec.has("/a") and not rec.has("/c") and not rec.has("/z")
    stamps, (a, b) = rec.paired("/a", "/b")
    assert stamps.tolist() == [2, 3] and a.position.tolist() == [[2], [3]] and b.position.tolist() == [[20], [30]]
    assert rec.topic("/a") is rec.topic("/a")                      # read once
    with pytest.raises(NotAnalysable, match=r"^no per-step topic /z in /r \(topics: /a, /b, /c\)$"):
        rec.topic("/z")


def described_bag(bag_dir, texts=(), design=None, records=()):
    """A bag of two states with the given run description messages, controller design text and records."""
    with BagWriter(bag_dir) as writer:
        for name, values in records:
            writer.add_metadata(name, values)
        for topic in ("/joint_states", rd.TOPIC, "/arm/controller_design"):
            writer.add_topic(topic, TOPICS.get(topic, rd.TYPE), qos_profiles_yaml())
        for i, text in enumerate(texts):
            writer.write(rd.TOPIC, _string(text), 10 + i, 10 + i)
        if design is not None:
            writer.write("/arm/controller_design", _string(design), 20, 20)
        for k in range(2):
            writer.write("/joint_states", cdr.encode_joint_state(k, ("link1",), [0.0]), 30 + k, 30 + k)
    return bag_dir


def test_the_nodes_description_wins_over_the_launchers_record(tmp_path):
    sim = rd.message("sim", {"system": "flex2", "scenario": "flex2-step", "run_settings": '{"controller": "pd"}',
                             "window": [0.5, 1.0]}, ())
    bag = described_bag(tmp_path / "run", [sim], design='{"K": 1}', records=[
        ("arm_run", {"scenario": '"other"', "layout": '"composed"'})])
    rec = load(bag)
    assert rec.scenario == "flex2-step" and rec.window == (0.5, 1.0) and rec.run_info["layout"] == "composed"
    assert rec.design == {"K": 1} and not rec.truncated


@pytest.mark.parametrize("where", ["arm_run", "design", "description"])
def test_damaged_metadata_is_a_one_line_refusal_naming_it(tmp_path, where):
    bag = described_bag(tmp_path / "run", texts=["{not json"] if where == "description" else (),
                        design="{not json" if where == "design" else None,
                        records=[("arm_run", {"scenario": "{not json"})] if where == "arm_run" else ())
    expected = {"arm_run": f"{bag}: the arm_run metadata's 'scenario' is not JSON",
                "design": f"{bag}: a /arm/controller_design message is not JSON",
                "description": f"{bag}: {rd.TOPIC} message 1"}[where]
    with pytest.raises(NotAnalysable) as err:
        load(bag)
    assert str(err.value).startswith(expected) and "the recording is damaged" in str(err.value)


def test_a_reindexed_or_gapped_recording_says_so(tmp_path):
    gapped = load(described_bag(tmp_path / "lost", records=[(LOST_RECORD, {"/joint_states": "7", "/clock": "2"})]))
    assert gapped.truncated and gapped.truncation_reason == "the recorder lost 7 /joint_states, 2 /clock messages"
    both = load(described_bag(tmp_path / "both", records=[("arm_reindex", {"truncated": "cut at 5", "original": "x"}),
                                                           (LOST_RECORD, {"/clock": "1"})]))
    assert both.truncation_reason == "reindexed after: cut at 5; the recorder lost 1 /clock messages"


def test_a_recording_says_what_it_holds(tmp_path):
    rec = load(write_bag(tmp_path / "run"))
    rec.run_info["overrides"] = {"controller": "pd", "k_t": 0.8}
    text = repr(rec)
    assert text.splitlines()[:3] == [f"Recording {tmp_path / 'run'}", "  flex2 flex2-point (controller=pd, k_t=0.8)",
                                     f"  t = 0–{(N - 1) * TS_NS / 1e9:g} s, {N} states; joints {list(JOINTS)}"]
    assert "  controller design: gains, K" in text and "TRUNCATED" not in text
    cut = Recording(Path("/r"), truncated=True, truncation_reason="cut")
    assert repr(cut).splitlines() == ["Recording /r", "  no arm_run metadata (a foreign recording)", "  topics: ",
                                      "  TRUNCATED: cut"]


def test_what_a_series_and_a_recording_hold_when_nothing_is_said():
    s = Series("/x", np.array([5], dtype=np.int64), ("a",), {"position": np.array([[1.0]])})
    assert (s.duplicates, s.malformed) == (0, 0)
    assert np.array_equal(s.at([5, 6]).position, [[1.0], [np.nan]], equal_nan=True)   # one row: found and not
    rec = Recording(Path("/r"))
    assert (rec.run_info, rec.design, rec.diagnostics, rec.truncated, rec.truncation_reason, rec.topic_types) == \
        ({}, None, [], False, "", {})
    assert repr(Series("/x", np.array([1, 2, 3]) * 10**9, (), {})).startswith("Series(/x: 3 stamps, 1–3 s; ")


def test_a_series_answers_no_dunder_and_no_field_before_it_has_fields():
    s = small([10], position=[[1, 2]])
    with pytest.raises(AttributeError) as caught:
        s.__array_interface__                      # numpy's probe: a plain AttributeError, not a list of fields
    assert str(caught.value) == "__array_interface__"
    bare = Series.__new__(Series)                  # as copy and pickle make it, before its fields are set
    with pytest.raises(AttributeError, match="^position$"):
        bare.position


def test_a_recording_of_a_system_not_installed_or_not_told_names_every_installed_one(tmp_path):
    from arm_common import system
    installed = ", ".join(system.names())
    with pytest.raises(NotAnalysable, match=rf"which is not installed here; pass --system \({installed}\)$"):
        Recording(Path("/r"), run_info={"system": "no_such_arm"}).system
    with pytest.raises(NotAnalysable, match=rf"match no single installed system\); pass --system \({installed}\)$"):
        Recording(Path("/r")).system


def test_a_per_step_topic_of_no_recorded_type_is_refused_by_name():
    rec = Recording(Path("/r"), raw={"/x": []})
    with pytest.raises(NotAnalysable, match=r"^/x \(unknown type\) is not a per-step topic"):
        rec.topic("/x")


def test_the_time_slice_keeps_a_message_too_short_for_a_stamp_and_tests_one_just_long_enough():
    from arm_analysis.recording import stamp_between
    keep = stamp_between(1.0, 2.0)
    stamped = cdr.encode_clock(5 * 10**9)[:12]            # exactly the header and a stamp: 5 s, outside
    assert len(stamped) == 12 and not keep(stamped) and keep(stamped[:11]) and keep(cdr.encode_clock(10**9))


def test_a_recordings_summary_names_its_system_its_topics_and_design(bag, tmp_path):
    rec = load(bag)
    del rec.run_info["system"]
    lines = repr(rec).splitlines()
    assert lines[1] == "  ? flex2-point"
    assert lines[3] == "  topics: " + ", ".join(f"{name} ({n})" for name, n in rec.topics.items())
    assert lines[3].startswith("  topics: /clock (40), /joint_states (41)") and lines[4].startswith("  controller design: ")
    report = load(bag).write_report(tmp_path / "out")
    assert report["steps"] == N - 1 and any(p.suffix == ".png" for p in (tmp_path / "out").iterdir())
