"""arm_rrr.report: Table 4's metrics of the planned and the applied torques and the tracking, read from a
recording (here the numpy twin's arrays in a recording's shape)."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from arm_analysis.recording import NotAnalysable, Recording
from arm_common import system
from arm_common.cdr import encode_joint_state, encode_trajectory
from arm_rrr.model import RrrParams, forward_kinematics, inverse_kinematics
from arm_rrr.parameters import JOINT_NAMES, MOTOR_NAMES
from arm_rrr.planning.square_task import square_path
from arm_rrr.planning.torque_metrics import torque_metrics
from arm_rrr.report import (RrrRecording, analyse, analyse_recording, draw_plots, from_recording, markdown,
                            plant_model, published_row, report_of, situation)
from arm_rrr.system import rrr_twin


def by_name(nodes):
    return {n.name: n.params for n in nodes}


# --- a recording made by hand --------------------------------------------------------------------------------------

STATE, TRAJECTORY = "sensor_msgs/msg/JointState", "trajectory_msgs/msg/JointTrajectory"
TS = 0.005


def hand_recording(stamps_ref=(0, 1, 2, 3, 4), stamps_state=(0, 1, 2, 3, 4), current=True, k_t=0.5, **info):
    """An rrr recording of 4 planned steps of 5 ms: reference row k is k + (1, 2, 3) (positions), 10 × that
    (velocities), 100 × (accelerations), 1000 × (effort); the states are k − (0.1, 0.2, 0.3), listed in another
    order; the driver held current k (1, −1, 2), with a watchdog entry the report must not read."""
    ns = int(TS * 1e9)
    ref = [encode_trajectory(k * ns, JOINT_NAMES, k + np.array([1.0, 2.0, 3.0]), 10 * (k + np.array([1.0, 2.0, 3.0])),
                             100 * (k + np.array([1.0, 2.0, 3.0])), 1000 * (k + np.array([1.0, 2.0, 3.0])))
           for k in stamps_ref]
    order = [2, 0, 1]
    state = [encode_joint_state(k * ns, [JOINT_NAMES[i] for i in order], (k - np.array([0.1, 0.2, 0.3]))[order],
                                (-k + np.zeros(3))[order], np.zeros(3)) for k in stamps_state]
    raw = {"/arm/reference": ref, "/joint_states": state}
    types = {"/arm/reference": TRAJECTORY, "/joint_states": STATE, "/arm/motor_current": STATE}
    if current:
        raw["/arm/motor_current"] = [encode_joint_state(k * ns, ["watchdog/rrr_controller", *MOTOR_NAMES],
                                                        effort=[9.0, k, -k, 2 * k]) for k in range(5)]
    run_info = {"scenario": "rrr-square", "settings": {"case": "1a"},
                "nodes": {"rrr_reference": {"Ts": TS, "duration": 4 * TS, "method": "local_weighted", "k": 0.0,
                                            "alpha_1a": 0.0}, "sim": {"k_t": k_t}}, **info}
    return Recording(Path("hand"), run_info=run_info, raw=raw, topic_types=types)


def test_the_planned_samples_are_read_by_stamp_and_the_joints_by_name():
    rec = from_recording(hand_recording(stamps_ref=(0, 1, 3, 4, 6)))      # 2 lost; 6 is past the plan
    np.testing.assert_allclose(rec.t, [0.0, 0.005, 0.015, 0.02])
    k = np.array([0, 1, 3, 4])[:, None]
    np.testing.assert_array_equal(rec.q_ref, k + [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(rec.qd_ref, 10 * (k + [1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(rec.qdd_ref, 100 * (k + [1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(rec.tau_planned, 1000 * (k + [1.0, 2.0, 3.0]))
    np.testing.assert_allclose(rec.q, k - [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(rec.qd, np.repeat(-k, 3, axis=1).astype(float))
    np.testing.assert_array_equal(rec.tau_applied, 0.5 * k * [1.0, -1.0, 2.0])
    assert rec.expected_samples == 5 and rec.node("sim") == {"k_t": 0.5} and rec.node("other") == {}


def test_a_missing_state_or_current_is_nan():
    rec = from_recording(hand_recording(stamps_state=(0, 1, 3, 4), current=False))
    assert np.all(np.isnan(rec.q[2])) and np.all(np.isfinite(rec.q[[0, 1, 3]]))
    assert np.all(np.isnan(rec.tau_applied))


def test_without_a_planned_reference_sample_there_is_nothing_to_analyse():
    with pytest.raises(NotAnalysable, match=r"^hand: no /arm/reference sample of the planned trajectory was "
                                            r"recorded$"):
        from_recording(hand_recording(stamps_ref=(7, 8)))
    rec = hand_recording()
    del rec.raw["/arm/reference"]
    with pytest.raises(NotAnalysable):
        from_recording(rec)


def test_a_recording_without_the_grid_in_its_metadata_is_read_on_the_sources_grid():
    rec = hand_recording()
    rec.run_info["nodes"] = {}
    assert from_recording(rec).expected_samples == 2001     # 2 s every 1 ms, as the source


def square_recording(delta=0.01, nan_row=None, window_info=None):
    """Three samples on the square at α = 45°; the arm measured turned by δ about its base."""
    t = np.array([0.0, 0.5, 1.0])
    p = square_path(t)[0]
    q_ref = inverse_kinematics(p[:, 0], p[:, 1], np.full(3, math.radians(45.0)))
    q = q_ref + [delta, 0.0, 0.0]
    tau = np.array([[3.0, 4.0, 0.0], [0.0, -5.0, 12.0], [1.0, 2.0, 2.0]])
    applied = 2.0 * tau
    if nan_row is not None:
        applied[nan_row] = np.nan
        q[nan_row] = np.nan
    return RrrRecording(t, q_ref, np.zeros((3, 3)), np.zeros((3, 3)), tau, q, np.zeros((3, 3)), applied, 3,
                        {"scenario": "rrr-square", "settings": {"case": "2c"},
                         "nodes": {"rrr_reference": {"method": "local_unweighted", "k": 0.0,
                                                     "alpha_1a": math.radians(15.0)},
                                   "rrr_controller": {"omega_n": 25.0, "zeta": 0.9}, "sim": {"k_t": 2.0}}},
                        [], False, "")


def test_the_metrics_of_both_torques_and_the_tracking_by_hand():
    """Planned |τ| = 5, 13, 3: E = 7, ‖τ‖∞ = (3, 5, 12); applied twice that. Turning the whole arm by δ about the
    base moves the hand 2 |p| sin(δ/2) off the square, and the joints off the reference by δ (θ1 alone)."""
    delta = 0.01
    report = analyse(square_recording(delta))
    assert (report["E"], report["tau_max"]) == (7.0, [3.0, 5.0, 12.0])
    assert (report["E_applied"], report["tau_max_applied"]) == (14.0, [6.0, 10.0, 24.0])
    off = [2 * np.hypot(*square_path(t)[0]) * math.sin(delta / 2) for t in (0.0, 0.5, 1.0)]
    tr = report["tracking"]
    assert tr["ee_max_m"] == pytest.approx(max(off), rel=1e-9) and tr["ee_final_m"] == pytest.approx(off[-1], rel=1e-9)
    assert tr["ee_rms_m"] == pytest.approx(math.sqrt(np.mean(np.square(off))), rel=1e-9)
    assert tr["joint_max_rad"] == pytest.approx(delta) and tr["reference_ee_max_m"] < 1e-12
    assert (report["window"], report["samples"], report["expected_samples"]) == ([0.0, 1.0], 3, 3)


def test_a_sample_without_a_state_or_a_current_is_left_out():
    report = analyse(square_recording(nan_row=1))
    assert report["E"] == 7.0 and (report["E_applied"], report["tau_max_applied"]) == (8.0, [6.0, 8.0, 4.0])
    assert report["tracking"]["ee_final_m"] > 0 and report["samples"] == 3


def test_nothing_measured_gives_nan_tracking():
    rec = square_recording()
    rec.q[:] = np.nan
    rec.tau_applied[:] = np.nan
    report = analyse(rec)
    assert all(math.isnan(report["tracking"][k]) for k in ("ee_max_m", "ee_rms_m", "ee_final_m", "joint_max_rad"))
    assert math.isnan(report["E_applied"]) and all(math.isnan(v) for v in report["tau_max_applied"])


def test_a_window_keeps_its_samples_and_is_never_compared_with_the_table():
    report = analyse(square_recording(), window=(0.4, 1.0))
    assert (report["window"], report["samples"], report["E"]) == ([0.4, 1.0], 2, 8.0)
    assert report["published"] is None
    with pytest.raises(NotAnalysable, match=r"^no planned sample in the window \[1\.5, 2\.0\] s$"):
        analyse(square_recording(), window=(1.5, 2.0))


def test_the_case_and_its_resolution_as_the_reference_planned_it():
    report = analyse(square_recording())
    assert (report["case"], report["situation"], report["method"], report["optimised"]) == \
        ("2c", "k = 0; α_1A = 15°", "local_unweighted", [])
    assert (report["k"], report["alpha_1a_deg"], report["vertex_alphas_deg"]) == (0.0, pytest.approx(15.0), None)
    assert (report["mass_matrix"], report["plant_mass_matrix"]) == ("textbook", "textbook")
    assert report["controller"] == {"law": "computed torque + PD", "omega_n": 25.0, "zeta": 0.9, "k_t": 2.0,
                                    "model": "textbook"}
    assert (report["system"], report["scenario"], report["settings"]) == ("rrr", "rrr-square", {"case": "2c"})
    rec = square_recording()
    rec.run_info["settings"] = {"case": "3"}
    rec.run_info["nodes"]["rrr_reference"] = {"method": "global_weighted", "k": 0.7, "alpha_1a": 0.1,
                                              "later_alphas": [0.2, 0.3, 0.4, 0.5], "mass_matrix": "published"}
    report = analyse(rec)
    assert report["k"] is None and report["optimised"] == ["vertex_alphas"]
    assert report["vertex_alphas_deg"] == pytest.approx(np.degrees([0.1, 0.2, 0.3, 0.4, 0.5]).tolist())
    assert report["mass_matrix"] == "published"
    rec.run_info["settings"] = {}
    rec.run_info["nodes"]["rrr_reference"] = {}
    report = analyse(rec)
    assert (report["case"], report["situation"], report["optimised"], report["alpha_1a_deg"]) == ("?", "", [], None)


def test_the_run_summary_from_the_diagnostics():
    rec = square_recording()
    rec.diagnostics = [{"name": "sim", "message": "stepping", "values": {"steps": "1"}},
                       {"name": "current_driver", "message": "ok", "values": {"rejected": "3", "saturated": "1"}},
                       {"name": "sim", "message": "run complete", "values": {
                           "steps": "2001", "wall_s": "4.5", "steps_per_s": "444.7", "stale": "2",
                           "retransmits": "5", "exit_code": "0"}}]
    rec.truncated, rec.truncation_reason = True, "the recorder was killed"
    report = analyse(rec)
    assert (report["steps"], report["wall_s"], report["steps_per_s"]) == (2001, 4.5, 444.7)
    assert report["counts"] == {"rejected": 3, "saturated": 1, "stale": 2, "retransmits": 5}
    assert (report["sim_exit_code"], report["sim_message"]) == (0, "run complete")
    assert (report["truncated"], report["truncation_reason"]) == (True, "the recorder was killed")
    quiet = analyse(square_recording())
    assert (quiet["steps"], quiet["sim_exit_code"], quiet["sim_message"]) == (0, None, "")
    assert math.isnan(quiet["wall_s"]) and math.isnan(quiet["steps_per_s"])
    assert quiet["counts"] == {"rejected": 0, "saturated": 0, "stale": 0, "retransmits": 0}


def test_the_published_row_only_for_the_printed_case():
    assert published_row("1a", {}) == {"E": 51.03, "tau_max": [82.63, 32.31, 8.77]}
    assert published_row("5a", {"Ts": 1e-3, "duration": 2.0, "k": None}) == {"E": 66.65,
                                                                             "tau_max": [178.82, 28.20, 8.26]}
    for case, settings in (("1b", {}), ("1a", {"k": 0.0}), ("1a", {"alpha_1a_deg": 0.0}), ("1a", {"Ts": 2e-3}),
                           ("1a", {"duration": 1.0})):
        assert published_row(case, settings) is None, (case, settings)


def test_the_comparison_with_the_published_row():
    rec = square_recording()
    rec.run_info["settings"] = {"case": "2a"}
    report = analyse(rec)
    pub = report["published"]
    assert (pub["E"], pub["tau_max"]) == (48.63, [50.33, 30.00, 8.71])
    assert pub["E_relative_difference"] == pytest.approx((7.0 - 48.63) / 48.63)
    assert pub["tau_max_relative_difference"] == pytest.approx([(3 - 50.33) / 50.33, (5 - 30) / 30,
                                                               (12 - 8.71) / 8.71])
    text = markdown(report)
    assert "| published (Table 4) | 48.63 | 50.33 | 30.00 | 8.71 |" in text
    assert f"| planned − published | {100 * (7 - 48.63) / 48.63:+.2f} % |" in text
    assert "The published values need `--set mass_matrix=published`" in text


@pytest.mark.parametrize("case, text", [("1a", "k = 0; α_1A = 0°"), ("1b", "k optimised; α_1A = 0°"),
                                        ("2g", "k = 0; α_1A optimised"), ("2h", "k optimised; α_1A optimised"),
                                        ("3", "α at the 5 vertices optimised"),
                                        ("5c", "α_1A = 30°; 60°, 45°, 22.5°, 18°")])
def test_the_situation_column(case, text):
    assert situation(case) == text


def test_the_markdown_names_the_case_its_inputs_and_the_run():
    rec = square_recording()
    rec.truncated, rec.truncation_reason = True, "killed"
    text = markdown(analyse(rec))
    lines = text.splitlines()
    assert lines[0] == "# rrr-square: case 2c (k = 0; α_1A = 15°)"
    assert lines[2] == "local_unweighted, k = 0, α_1A = 15.0000°"
    assert "Planned torques with the **textbook** mass matrix; the plant and the controller's model are textbook. " \
           "Metrics of eq 60 over 3 samples (t ∈ [0, 1] s)." in text
    assert "| planned (reference) | 7.00 | 3.00 | 5.00 | 12.00 |" in text
    assert "| applied (closed loop) | 14.00 | 6.00 | 10.00 | 24.00 |" in text
    assert "published (Table 4)" not in text and text.endswith("; recording TRUNCATED (killed)\n")
    assert "Tracking: end effector max " in text and "Run: 0 steps" in text


def test_the_markdown_of_an_optimised_square_case_and_of_missing_samples():
    rec = square_recording()
    rec.run_info["settings"] = {"case": "4"}
    rec.run_info["nodes"]["rrr_reference"] = {"method": "global_unweighted", "alpha_1a": 0.0,
                                              "later_alphas": [0.5, 0.5, 0.5, 0.5]}
    rec.expected_samples = 5
    report = analyse(rec, window=(0.0, 2.0))
    text = markdown(report)
    assert "global_unweighted, α at the vertices = (0.00, 28.65, 28.65, 28.65, 28.65)° (optimised: vertex_alphas)" \
        in text
    assert text.endswith("; only 3 of 5 samples recorded\n")
    assert not markdown(analyse(rec, window=(0.0, 1.0))).endswith("recorded\n")   # a window of its own


def test_the_plant_model_is_the_sims_arm_or_table_2():
    rec = square_recording()
    assert plant_model(rec) == RrrParams()
    rec.run_info["nodes"]["sim"] = {"lengths": [1.0, 0.9, 0.8], "masses": [4.0, 2.0, 1.0]}
    assert plant_model(rec) == RrrParams(lengths=(1.0, 0.9, 0.8), masses=(4.0, 2.0, 1.0))


def recording_from_twin(params, twin, run_settings):
    tr = twin.extra["trajectory"]
    n = len(tr.t)
    return RrrRecording(tr.t, tr.q, tr.qd, tr.qdd, tr.tau, twin.x[:n, :3], twin.x[:n, 3:],
                        params["sim"]["k_t"] * twin.current[:n], n,
                        {"scenario": "rrr-square", "settings": run_settings, "nodes": params},
                        [], False, "")


def test_the_figures_hold_the_recordings_curves(tmp_path):
    rec = from_recording(hand_recording())
    report = analyse(rec)
    data = draw_plots(rec, report, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm_square.png", "torques.png", "tracking.png"]
    x, y = data["torques.png"]["planned"]                     # the last axis: joint 3
    np.testing.assert_array_equal(x, rec.t)
    np.testing.assert_array_equal(y, rec.tau_planned[:, 2])
    np.testing.assert_array_equal(data["torques.png"]["applied"][1], rec.tau_applied[:, 2])
    square = square_path(np.linspace(0.0, 2.0, 401))[0]
    np.testing.assert_array_equal(data["arm_square.png"]["square"][0], square[:, 0])
    tip = forward_kinematics(rec.q, RrrParams())
    np.testing.assert_allclose(data["arm_square.png"]["end effector"][1], tip[:, 1])
    np.testing.assert_allclose(data["tracking.png"]["θ2 − θ2,ref"][1], rec.q[:, 1] - rec.q_ref[:, 1])


def test_a_recordings_report_is_written_beside_it_or_where_asked(tmp_path):
    report = analyse_recording(hand_recording(), out=tmp_path / "out")
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == ["arm_square.png", "report.json", "report.md", "torques.png", "tracking.png"]
    assert json.loads((tmp_path / "out" / "report.json").read_text())["samples"] == report["samples"] == 5
    assert (tmp_path / "out" / "report.md").read_text() == markdown(report)
    analyse_recording(hand_recording(), plots=False, out=tmp_path / "plain")
    assert sorted(p.name for p in (tmp_path / "plain").iterdir()) == ["report.json", "report.md"]
    assert json.dumps(report_of(hand_recording()), default=str) == json.dumps(report, default=str)


def test_report_gives_the_source_metrics_of_both_torques(twin_1a, settings):
    params, twin = twin_1a
    report = analyse(recording_from_twin(params, twin, run_settings=settings(duration=0.6)))
    E, tau_max = torque_metrics(twin.extra["trajectory"].tau)
    assert report["E"] == E and report["tau_max"] == tau_max.tolist()
    applied = torque_metrics(params["sim"]["k_t"] * twin.current)
    assert report["E_applied"] == applied[0]
    assert report["published"] is None  # a shortened run is not the printed case
    assert report["mass_matrix"] == "textbook" and report["plant_mass_matrix"] == "textbook"
    assert report["tracking"]["joint_max_rad"] < 1e-3 and report["tracking"]["ee_max_m"] < 2e-3
    assert "| planned (reference) |" in markdown(report)


def test_report_compares_with_the_visible_row_only_for_the_printed_case(settings):
    nodes = system.resolve("rrr", settings(case="1a", mass_matrix="published"))
    params = by_name(nodes)
    twin = rrr_twin(nodes)
    report = analyse(recording_from_twin(params, twin, run_settings=settings(mass_matrix="published")))
    assert abs(report["published"]["E_relative_difference"]) < 5e-3
    assert report["mass_matrix"] == "published"
    text = markdown(report)
    assert "published (Table 4) | 51.03 | 82.63 | 32.31 | 8.77" in text
