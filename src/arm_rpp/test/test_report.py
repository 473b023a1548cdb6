"""arm_rpp.report: the step metrics, the paper's claims and the LQR gains read from a recording (here the offline
twin's arrays in a recording's shape)."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from arm_analysis import report_writer
from arm_analysis.recording import NotAnalysable, Recording
from arm_analysis.step_metrics import step_metrics
from arm_common.cdr import encode_joint_state, encode_trajectory
from arm_rpp import report as rpp_report
from arm_rpp.controller import RppController
from arm_rpp.lqr import PUBLISHED_GAINS, gain_set
from arm_rpp.model import JOINT_NAMES
from arm_rpp.report import (CLAIMS, NO_OVERSHOOT_PCT, SMALL_OVERSHOOT_PCT, analyse, claim_rows, claims_table,
                            disagreements, dominant_real_pole, from_recording, gains_of, gains_table, joint_step,
                            lqr_reproduction, markdown, metrics_table, smoothness_rows, step_table, unreached_notes)


# --- a recording made by hand --------------------------------------------------------------------------------------

STATE, TRAJECTORY = "sensor_msgs/msg/JointState", "trajectory_msgs/msg/JointTrajectory"


def hand_recording(state_stamps=(0, 1, 2, 3), reference_stamps=(0, 1, 2, 3, 9), **run_info):
    """States at t_k = k ms with positions k (1, 2, 3) and, as effort, the torque 10 k (1, 2, 3) held over the
    step that ended there; the joints listed in another order, and an aux entry; the reference 10 at every joint."""
    ns = 1_000_000
    names = ["joint3", "joint1_aux", "joint1", "joint2"]
    states = [encode_joint_state(k * ns, names, [3 * k, -1.0, k, 2 * k], [0.0] * 4, [30 * k, math.nan, 10 * k, 20 * k])
              for k in state_stamps]
    refs = [encode_trajectory(k * ns, JOINT_NAMES, [10.0] * 3, [0.0] * 3, [0.0] * 3) for k in reference_stamps]
    return Recording(Path("hand"), run_info={"scenario": "rpp-step", **run_info},
                     raw={"/joint_states": states, "/arm/reference": refs},
                     topic_types={"/joint_states": STATE, "/arm/reference": TRAJECTORY})


def test_the_stamps_with_a_state_and_a_reference_and_the_torque_held_from_each():
    rec = from_recording(hand_recording(state_stamps=(0, 1, 2, 3), reference_stamps=(1, 2, 3, 9)))
    np.testing.assert_allclose(rec.t, [0.001, 0.002, 0.003])
    np.testing.assert_array_equal(rec.y, [[1, 2, 3], [2, 4, 6], [3, 6, 9]])
    np.testing.assert_array_equal(rec.r, np.full((3, 3), 10.0))
    # The effort of the state at t_k+1 was held over [t_k, t_k+1): u(t_k) = 10 (k + 1) (1, 2, 3); none after the last.
    np.testing.assert_array_equal(rec.u[:2], [[20, 40, 60], [30, 60, 90]])
    assert np.all(np.isnan(rec.u[2]))
    assert rec.run_info == {"scenario": "rpp-step"} and rec.design is None and rec.path == Path("hand")


def test_a_recording_without_states_or_references_cannot_be_analysed():
    rec = hand_recording()
    del rec.raw["/arm/reference"]
    with pytest.raises(NotAnalysable, match=r"^hand: no /arm/reference in the recording$"):
        from_recording(rec)
    rec = hand_recording()
    del rec.raw["/joint_states"]
    with pytest.raises(NotAnalysable, match=r"^hand: no /joint_states in the recording$"):
        from_recording(rec)
    with pytest.raises(NotAnalysable, match=r"^hand: fewer than two states with a matching reference were recorded$"):
        analyse(from_recording(hand_recording(reference_stamps=(3,))))


def test_the_window_is_the_scenarios_within_the_run():
    rec = from_recording(hand_recording(window=[0.0015, 1.0]))
    report = analyse(rec)
    assert report["window"] == [0.0015, 0.003] and report["samples"] == 2
    assert analyse(rec, window=(0.0, 0.002))["window"] == [0.0, 0.002]
    assert analyse(from_recording(hand_recording()))["window"] == [0.0, 0.003]      # no window: the whole run
    with pytest.raises(NotAnalysable, match=r"^fewer than two samples in the window \[0\.0025, 0\.003\] s$"):
        analyse(rec, window=(0.0025, 1.0))


def test_the_step_table_targets_the_first_reference():
    t = np.array([0.0, 1.0, 2.0])
    y = np.array([[0.0, 0.0, 0.0], [4.0, 1.0, 1.0], [5.0, 2.0, 2.0]])
    r = np.array([[5.0, 2.0, 4.0], [9.0, 9.0, 9.0], [9.0, 9.0, 9.0]])
    table = step_table(t, y, r, np.zeros((3, 3)))
    assert [table[j]["target"] for j in JOINT_NAMES] == [5.0, 2.0, 4.0]
    assert [table[j]["final"] for j in JOINT_NAMES] == [5.0, 2.0, 2.0]


@pytest.mark.parametrize("overshoot, small, none", [(0.5, False, True), (0.51, True, False), (10.0, True, False),
                                                    (10.01, False, False), (-1.0, False, True)])
def test_the_claims_thresholds(overshoot, small, none):
    """"No overshoot" is at most 0.5 %, "small" more than that and at most 10 %, fixed before any run."""
    assert (NO_OVERSHOOT_PCT, SMALL_OVERSHOOT_PCT) == (0.5, 10.0)
    by_claim = {c.text: c for c in CLAIMS}
    assert by_claim["small overshoot"].holds(overshoot) is small and by_claim["no overshoot"].holds(overshoot) is none
    assert [(c.controller, c.joint, c.text) for c in CLAIMS] == [("pid_parallel", "joint1", "small overshoot"),
                                                                  ("pid_parallel", "joint2", "no overshoot"),
                                                                  ("pid_parallel", "joint3", "small overshoot")]


def steps(**overshoots):
    return {j: {"overshoot_pct": overshoots.get(j, 0.0), "peak_effort": 10.0, "max_effort_change": 5.0,
                "rise_s": 1.0, "settling_s": 2.0, "rms_effort": 1.0} for j in JOINT_NAMES}


def test_claim_rows_for_the_controllers_that_ran():
    rows = claim_rows({"pid_parallel": steps(joint1=5.0, joint2=3.0, joint3=0.2), "lqr": steps()})
    assert rows == [{"controller": "pid_parallel", "joint": "joint1", "claim": "small overshoot", "overshoot_pct": 5.0,
                     "agrees": True},
                    {"controller": "pid_parallel", "joint": "joint2", "claim": "no overshoot", "overshoot_pct": 3.0,
                     "agrees": False},
                    {"controller": "pid_parallel", "joint": "joint3", "claim": "small overshoot", "overshoot_pct": 0.2,
                     "agrees": False}]
    assert claim_rows({"lqr": steps()}) == []


def test_the_lqr_is_the_smoothest_only_below_every_other_in_both_measures():
    smooth = {**steps(), "joint2": {**steps()["joint2"], "peak_effort": 1.0, "max_effort_change": 1.0}}
    others = {"pid_parallel": steps(), "pid_interactive": {**steps(), "joint2": {**steps()["joint2"],
                                                                                "peak_effort": 0.5}}}
    rows = smoothness_rows({"lqr": smooth, **others})
    assert [r["joint"] for r in rows] == list(JOINT_NAMES)
    assert [r["agrees"] for r in rows] == [False, False, False]     # equal on 1, 3; on 2 a PID peaks lower
    assert rows[1] == {"joint": "joint2", "claim": "LQR: smoothest torques", "agrees": False, "lqr_peak_effort": 1.0,
                       "others_min_peak_effort": 0.5}
    rows = smoothness_rows({"lqr": smooth, "pid_parallel": steps()})
    assert [r["agrees"] for r in rows] == [False, True, False]
    assert smoothness_rows({"pid_parallel": steps()}) == [] and smoothness_rows({"lqr": steps()}) == []


def test_the_lqr_gains_beside_the_published_ones():
    rows = lqr_reproduction()
    assert list(rows) == list(JOINT_NAMES)
    for j, row in rows.items():
        assert row["published"] == list(PUBLISHED_GAINS[j])
        for which, r in (("printed_weights", {"joint1": 100.0, "joint2": 100.0, "joint3": 10.0}[j]),
                         ("reproducing_weights", {"joint1": 1e4, "joint2": 1e4, "joint3": 10.0}[j])):
            k = np.array(row[which]["k"])
            assert row[which]["R"] == r and k.tolist() == gain_set(j, which).tolist()
            assert row[which]["max_abs_difference"] == pytest.approx(np.max(np.abs(k - PUBLISHED_GAINS[j])))
            assert row[which]["max_relative_difference"] == pytest.approx(
                np.max(np.abs(k - PUBLISHED_GAINS[j]) / np.abs(PUBLISHED_GAINS[j])))


def test_the_gains_of_the_design_record():
    joints = {"joint1": {"k": [1.0, 2.0], "form": "x"}, "joint2": {"form": "printed_parallel", "K": 1.0, "Ti": 2.0,
                                                                   "Td": 3.0, "kp": 4.0, "ki": 5.0, "kd": 6.0, "n": 7}}
    assert gains_of("lqr", {"joint1": joints["joint1"]}) == {"joint1": [1.0, 2.0]}
    assert gains_of("pid_parallel", {"joint2": joints["joint2"]}) == {"joint2": {
        "form": "printed_parallel", "K": 1.0, "Ti": 2.0, "Td": 3.0, "kp": 4.0, "ki": 5.0, "kd": 6.0}}


def test_the_run_summary_from_the_diagnostics():
    rec = from_recording(hand_recording())
    rec.diagnostics = [{"name": "current_driver", "message": "", "values": {"rejected": "2"}},
                       {"name": "sim", "message": "run complete", "values": {
                           "steps": "15000", "wall_s": "30.5", "steps_per_s": "491.8", "stale": "1",
                           "retransmits": "4", "exit_code": "0"}}]
    report = analyse(rec)
    assert (report["steps"], report["wall_s"], report["steps_per_s"], report["sim_exit_code"]) == (15000, 30.5,
                                                                                                  491.8, 0)
    assert report["counts"] == {"rejected": 2, "stale": 1, "retransmits": 4} and report["sim_message"] == "run complete"
    quiet = analyse(from_recording(hand_recording()))
    assert (quiet["steps"], quiet["sim_exit_code"], quiet["sim_message"]) == (3, None, "")   # 4 states: 3 steps
    assert quiet["counts"] == {"rejected": 0, "stale": 0, "retransmits": 0}
    assert quiet["controller"] == "unknown" and quiet["model"] is None and quiet["gains"] == {}
    assert analyse(from_recording(hand_recording(settings={"controller": "lqr"})))["controller"] == "lqr"


def test_the_metrics_table_and_what_is_not_reached():
    row = {"overshoot_pct": 1.234, "rise_s": 0.5, "settling_s": math.nan, "peak_effort": 12345.0,
           "rms_effort": 0.1234567, "max_effort_change": 3.0}
    table = metrics_table({"A": {"joint1": row}}, "joint1").splitlines()
    assert table[0] == ("| controller | overshoot % | rise 10-90 % [s] | settling 2 % [s] | peak abs u | RMS u | "
                        "largest change of u |")
    assert table[2] == "| A | 1.23 | 0.500 | not reached | 1.234e+04 | 0.1235 | 3 |"


def test_the_claims_table_and_the_sentence_on_the_disagreements():
    claims = claim_rows({"pid_parallel": steps(joint1=5.0, joint2=3.0, joint3=0.2)})
    smooth = [{"joint": "joint2", "claim": "LQR: smoothest torques", "agrees": True, "lqr_peak_effort": 1.0,
               "others_min_peak_effort": 2.5}]
    text = claims_table(claims, smooth).splitlines()
    assert text[2] == "| PID parallel (eq 9), joint1: small overshoot | overshoot 5.00 % | agrees |"
    assert text[3] == "| PID parallel (eq 9), joint2: no overshoot | overshoot 3.00 % | **disagrees** |"
    assert text[5] == "| LQR: smoothest torques, joint2 | peak abs u 1 against 2.5 for the best PID | agrees |"
    assert disagreements(claims, smooth) == (
        "The model disagrees with the paper: PID parallel (eq 9) on joint2 gives 3.0 % overshoot where the paper "
        "shows no overshoot; PID parallel (eq 9) on joint3 gives 0.2 % overshoot where the paper shows small "
        "overshoot.")
    assert disagreements([], [{**smooth[0], "agrees": False}]) == \
        "The model disagrees with the paper: the LQR's torques on joint2 are not the smoothest."
    assert disagreements([], []) == "The model agrees with every claim tested here."


def test_the_gains_table_with_and_without_the_gains_used():
    rows = lqr_reproduction()
    text = gains_table(rows).splitlines()
    assert text[0] == ("| joint | published | control.lqr, printed Q, R | control.lqr, printed Q, R = 10⁴ "
                       "(joints 1, 2) |") and text[1] == "|---|---|---|---|"
    assert text[4].startswith("| joint3 | [-8.6145, -12.4583, -18.4413, -28.5162] | [")
    assert "(R = 10; max diff " in text[4]
    used = gains_table(rows, {j: [0.0] * len(rows[j]["published"]) for j in rows}).splitlines()
    assert used[0].startswith("| joint | used | published |") and used[1] == "|---|---|---|---|---|"
    assert used[3].startswith("| joint2 | [0.0000, 0.0000] | [-0.0141, -0.0368] |")


def test_a_dominant_real_pole_ten_times_slower_than_the_next():
    assert dominant_real_pole([[-10.0, 0.0], [-1.0, 0.0]]) == -1.0
    assert dominant_real_pole([[-9.99, 0.0], [-1.0, 0.0]]) is None
    assert dominant_real_pole([[-2.0, 0.0]]) == -2.0 and dominant_real_pole([]) is None


def test_a_note_for_each_joint_the_run_did_not_settle():
    report = {"step": {**steps(), "joint1": {**steps()["joint1"], "settling_s": math.nan},
                       "joint3": {**steps()["joint3"], "rise_s": math.nan}},
              "design": {"joints": {"joint1": {"closed_loop_poles": [[-100.0, 0.0], [-2.0, 0.0]]}}}}
    assert unreached_notes(report) == [
        "joint1: not reached within the run. Its closed-loop response is first-order: the pole -2 1/s (τ = 0.5 s) "
        f"dominates, so a 10-90 % rise takes τ ln 9 ≈ {0.5 * math.log(9):.3g} s and 2 % settling τ ln 50 ≈ "
        f"{0.5 * math.log(50):.3g} s.",
        "joint3: not reached within the run."]
    assert unreached_notes({"step": steps(), "design": None}) == []


def test_the_markdown_of_a_pid_run():
    rec = from_recording(hand_recording(settings={"step": 10.0, "Ts": 0.001, "duration": 0.003}))
    rec.design = {"controller": "pid_parallel", "model": "transfer_function", "joints": {}}
    rec.truncated, rec.truncation_reason = True, "killed"
    text = markdown(analyse(rec))
    lines = text.splitlines()
    assert lines[0] == "# rpp-step: PID parallel (eq 9)"
    assert lines[2] == ("model `transfer_function`, step 10.0, Ts = 0.001 s, duration 0.003 s, window [0, 0.003] s; "
                        "u = joint torque [N·m] / force [N].")
    assert [line for line in lines if line.startswith("## ")] == ["## joint1", "## joint2", "## joint3",
                                                                 "## The paper's claims"]
    assert "LQR gains" not in text and text.endswith("; recording TRUNCATED (killed)\n")


def test_joint_step_against_known_arrays():
    t = np.arange(0.0, 10.0 + 1e-9, 1e-2)
    tau = 0.5
    y = 4.0 * (1 - np.exp(-t / tau))
    u = np.append(np.where(t[:-1] < 1.0, 3.0, -1.0), np.nan)
    m = joint_step(t, y, u, target=4.0)
    assert m["overshoot_pct"] == 0.0
    assert m["rise_s"] == pytest.approx(tau * math.log(9), abs=1e-3)
    assert m["settling_s"] == pytest.approx(tau * math.log(50), abs=1e-3)
    assert m["peak_effort"] == 3.0 and m["max_effort_change"] == 4.0  # from 0 to 3, then 3 → −1
    assert m["rms_effort"] == pytest.approx(math.sqrt((9.0 * 1.0 + 1.0 * 9.0) / 10.0), rel=1e-9)


def test_report_of_the_twin_is_the_twins_metrics(twin_recording):
    rec = twin_recording("pid_interactive")
    report = analyse(rec)
    for k, joint in enumerate(JOINT_NAMES):
        m = step_metrics(rec.t, rec.y[:, k], target=10.0)
        got = report["step"][joint]
        assert (got["overshoot_pct"], got["rise_s"], got["settling_s"]) == \
            (m.overshoot_pct, m.rise_time, m.settling_time)
        assert got["peak_effort"] == np.max(np.abs(rec.u[:-1, k]))
    assert report["controller"] == "pid_interactive" and report["claims"] == []
    assert report["gains"]["joint2"]["K"] == 30.0 and report["gains"]["joint2"]["ki"] == pytest.approx(1 / 6.0)


def test_report_states_the_claims_and_where_they_disagree(twin_recording):
    report = analyse(twin_recording("pid_parallel"))
    verdicts = {c["joint"]: c["agrees"] for c in report["claims"]}
    over = {j: report["step"][j]["overshoot_pct"] for j in JOINT_NAMES}
    # The thresholds are the report's (no overshoot ≤ 0.5 %, small ≤ 10 %), not fitted to these numbers.
    assert verdicts == {"joint1": 0.5 < over["joint1"] <= 10, "joint2": over["joint2"] <= 0.5,
                        "joint3": 0.5 < over["joint3"] <= 10}
    text = markdown(report)
    for joint, agrees in verdicts.items():
        if not agrees:
            assert f"on {joint} gives" in text and "disagrees with the paper" in text


def test_lqr_report_json_is_strict_and_names_the_gains(twin_recording):
    design = {**RppController("lqr", lqr_gains="reproducing_weights").design(), "command": "zoh"}
    report = analyse(twin_recording("lqr", duration=1.0, design=design))
    # The report names the gains of the run's design record (here designed, so unlike the printed constants).
    assert report["gains"] == {j: design["joints"][j]["k"] for j in JOINT_NAMES}
    assert report["gains"]["joint1"] != list(PUBLISHED_GAINS["joint1"])
    assert report["lqr_reproduction"]["joint2"]["reproducing_weights"]["R"] == 1e4
    text = json.dumps(report_writer.strict(report), allow_nan=False)  # NaN (not reached) → null
    back = json.loads(text)
    assert back["step"]["joint1"]["rise_s"] is None
    assert set(back["step"]["joint3"]) >= {"overshoot_pct", "rise_s", "settling_s", "peak_effort"}
    md = markdown(report)
    assert "τ ln 50" in md and "R = 10⁴" in md


def test_dominant_pole_only_when_real_and_separated():
    assert rpp_report.dominant_real_pole([[-100.0, 0.0], [-1.3, 0.0], [-3.5e-5, 0.0]]) == -3.5e-5
    assert rpp_report.dominant_real_pole([[-0.45, 0.38], [-0.45, -0.38]]) is None
    assert rpp_report.dominant_real_pole([[-1.0, 0.0], [-2.0, 0.0]]) is None




def test_the_figures_hold_each_joints_curves(tmp_path, twin_recording):
    rec = twin_recording("pid_parallel", duration=0.05)
    data = rpp_report.plot_joints({"A": rec}, tmp_path, "step", "title")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["step_joint1.png", "step_joint2.png", "step_joint3.png"]
    x, y = data["step_joint2.png"]["A"]
    np.testing.assert_array_equal(x, rec.t[:-1])
    np.testing.assert_array_equal(y, rec.u[:-1, 1])
    np.testing.assert_array_equal(data["step_joint3.png"]["reference"][1], rec.r[:, 2])


def test_a_recordings_report_is_written_where_asked(tmp_path):
    rec = hand_recording(settings={"controller": "pid_parallel"})
    report = rpp_report.analyse_recording(rec, out=tmp_path / "out")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["report.json", "report.md", "step_joint1.png",
                                                                   "step_joint2.png", "step_joint3.png"]
    assert (tmp_path / "out" / "report.md").read_text() == markdown(report)
    rpp_report.analyse_recording(rec, plots=False, out=tmp_path / "plain")
    assert sorted(p.name for p in (tmp_path / "plain").iterdir()) == ["report.json", "report.md"]
    assert json.dumps(rpp_report.report_of(rec), default=str) == json.dumps(report, default=str)
    assert rpp_report.load_recording(rec).y.tolist() == from_recording(rec).y.tolist()
