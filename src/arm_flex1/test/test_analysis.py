"""flex1's reading of a recording (arm_flex1.analysis): the link, the motor and the held current of known
arrays, the step response over the window, a real-time run beside its lockstep twin."""
import math

import numpy as np
import pytest

from arm_analysis.step_metrics import held_rms, step_metrics
from arm_flex1 import analysis
from flex1_recordings import CURRENT, DESIGN, LINK, Q, T_NS, realtime_recording, recording


def report_of(rec, window=None):
    return analysis.analyse(analysis.from_recording(rec), window)


def test_a_recording_is_read_as_the_link_the_motor_and_the_held_current():
    run = analysis.from_recording(recording(T_NS, Q, CURRENT, DESIGN))
    assert np.array_equal(run.t, T_NS / 1e9) and np.array_equal(run.q, Q) and np.array_equal(run.current, CURRENT)
    assert run.setpoint == 1.0
    missing = analysis.from_recording(recording(T_NS, Q, run_info={"nodes": {"flex1_controller": {"setpoint": 0.4}}}))
    assert missing.setpoint == 0.4 and np.isnan(missing.current).all()        # no current recorded, no design


def test_a_recording_without_states_or_a_set_point_is_refused():
    from arm_common.errors import RecordingUnreadable
    rec = recording(T_NS, Q)
    with pytest.raises(RecordingUnreadable, match=r"^/nowhere/run: no /arm/controller_design and no set point"):
        analysis.from_recording(rec)
    rec.raw.pop("/joint_states")
    with pytest.raises(RecordingUnreadable, match=r"^/nowhere/run: no /joint_states in the recording \(did the run "
                                                  r"start\? see its run/logs\)$"):
        analysis.from_recording(rec)


def test_the_step_response_is_read_over_the_window():
    diagnostics = [{"name": "sim", "message": "run complete", "values": {"steps": "10", "wall_s": "0.5",
                                                                         "steps_per_s": "20", "stale": "1",
                                                                         "retransmits": "2", "exit_code": "0"}},
                   {"name": "current_driver", "message": "", "values": {"rejected": "3", "saturated": "4"}}]
    rec = recording(T_NS, Q, CURRENT, DESIGN, {"scenario": "flex1-step", "window": [0.0, 0.8],
                                               "settings": {"Ts": 0.1}}, diagnostics)
    rep = report_of(rec)
    assert rep["window"] == [0.0, 0.8] and rep["samples"] == 9
    expected = step_metrics(T_NS[:9] / 1e9, LINK[:9], target=1.0)
    assert rep["step"]["overshoot_pct"] == expected.overshoot_pct and rep["step"]["rise_s"] == expected.rise_time
    assert rep["step"]["final_error_rad"] == LINK[8] - 1.0 and rep["step"]["i_star_a"] == 0.5
    assert rep["step"]["peak_current_a"] == 2.0 and rep["step"]["final_current_a"] == CURRENT[7]
    assert rep["step"]["rms_current_a"] == held_rms(T_NS[:9] / 1e9, CURRENT[:9])
    assert rep["peak_twist_rad"] == pytest.approx(0.05)
    assert (rep["steps"], rep["wall_s"], rep["steps_per_s"], rep["sim_exit_code"]) == (10, 0.5, 20.0, 0)
    assert rep["counts"] == {"rejected": 3, "saturated": 4, "stale": 1, "retransmits": 2}
    assert (rep["scenario"], rep["system"], rep["controller"], rep["sim_message"]) == (
        "flex1-step", "flex1", "lqr_gravity_ff", "run complete")
    assert rep["settings"] == {"Ts": 0.1} and rep["design"] == DESIGN and rep["truncated"] is False
    assert "realtime" not in rep
    whole = report_of(recording(T_NS, Q, CURRENT, DESIGN), window=(0.2, 5.0))
    assert whole["window"] == [0.2, 1.0] and whole["samples"] == 9 and whole["steps"] == 10
    assert math.isnan(whole["wall_s"]) and whole["sim_exit_code"] is None and whole["counts"]["rejected"] == 0


def test_a_window_of_fewer_than_two_states_is_refused_and_a_run_on_its_set_point_has_no_step():
    from arm_common.errors import ArmError
    with pytest.raises(ArmError, match=r"^/nowhere/run: fewer than two states in the window \[0\.5, 0\.5\] s$"):
        report_of(recording(T_NS, Q, CURRENT, DESIGN), window=(0.5, 0.5))
    resting = analysis.step_response(T_NS / 1e9, np.ones(11), CURRENT, 1.0, 0.5)
    assert all(math.isnan(resting[k]) for k in ("overshoot_pct", "rise_s", "settling_s"))
    assert resting["final_error_rad"] == 0.0 and resting["setpoint_rad"] == 1.0
    assert report_of(recording(T_NS, Q, CURRENT, {}, {"nodes": {"flex1_controller": {"setpoint": 1.0}}}))[
        "controller"] == "unknown"


def test_a_real_time_run_is_set_beside_its_lockstep_twin():
    from arm_analysis import loop_timing
    rec = realtime_recording()
    rep = report_of(rec)
    lock = rep["realtime"]["lockstep_step"]
    assert rep["realtime"]["timing"] == loop_timing.timing_report(loop_timing.loop_trace(rec.topic(
        "/arm/loop_timing")), 0.01, [])
    assert lock["overshoot_pct"] == rep["step"]["overshoot_pct"] and lock["rise_s"] == pytest.approx(
        rep["step"]["rise_s"], rel=1e-12)                  # the run is its twin: the same step
    assert lock["peak_current_a"] == rep["step"]["peak_current_a"]


def test_a_run_longer_than_the_longest_twin_has_none_beside_it():
    from arm_sim.twin import LONGEST_TWIN_S
    too_long = {"setpoint": 1.0, "duration": LONGEST_TWIN_S + 1, "Ts": 0.01}
    assert analysis.lockstep_step(too_long, (0.0, 1.0), 1.0, 0.5) is None     # at once: the twin is never run
    assert analysis.lockstep_step({**too_long, "duration": 0.5}, (0.0, 0.5), 1.0, 0.5)["setpoint_rad"] == 1.0


def test_the_window_keeps_the_samples_on_its_edges_and_two_are_enough():
    t = np.array([0.1 - 1.5e-9, 0.1 - 1e-9, 0.2, 0.3 + 1e-9, 0.3 + 1.5e-9])
    assert analysis.in_window(t, (0.1, 0.3)).tolist() == [False, True, True, True, False]
    rep = report_of(recording(T_NS, Q, CURRENT, DESIGN), window=(0.5, 0.6))
    assert rep["samples"] == 2 and rep["step"]["final_error_rad"] == LINK[6] - 1.0
    assert report_of(recording(T_NS, Q, CURRENT, DESIGN), window=(0.0, 0.6))["step"]["final_error_rad"] == \
        LINK[6] - 1.0


def test_a_step_is_there_when_the_window_starts_off_the_set_point():
    t = T_NS / 1e9
    starts_on = np.concatenate([[1.0], LINK[1:]])      # on the set point at the start, off it right after
    assert math.isnan(analysis.step_response(t, starts_on, CURRENT, 1.0, 0.5)["rise_s"])
    leaves_at_once = np.concatenate([[0.0], np.ones(10)])
    assert analysis.step_response(t, leaves_at_once, CURRENT, 1.0, 0.5)["rise_s"] == pytest.approx(0.08)


def test_the_runs_counts_default_to_zero_and_its_own_step_count_wins():
    rep = report_of(recording(T_NS, Q, CURRENT, DESIGN))
    assert rep["counts"] == {"rejected": 0, "saturated": 0, "stale": 0, "retransmits": 0}
    assert rep["truncation_reason"] == "" and rep["steps"] == 10
    status = [{"name": "sim", "message": "", "values": {"steps": "12"}}]
    assert report_of(recording(T_NS, Q, CURRENT, DESIGN, diagnostics=status))["steps"] == 12


def test_the_loops_period_is_the_sims_own_else_the_settings_else_1_ms():
    def rec(run_info):
        return recording(T_NS, Q, CURRENT, DESIGN, run_info)
    assert analysis.loop_ts(rec({"nodes": {"sim": {"Ts": 0.002}}, "settings": {"Ts": 0.005}})) == 0.002
    assert analysis.loop_ts(rec({"settings": {"Ts": 0.005}})) == 0.005
    assert analysis.loop_ts(rec({})) == 1e-3


def test_a_run_as_long_as_the_longest_twin_has_one(monkeypatch):
    monkeypatch.setattr(analysis, "LONGEST_TWIN_S", 0.5)
    settings = {"setpoint": 1.0, "duration": 0.5, "Ts": 0.01}
    assert analysis.lockstep_step(settings, (0.0, 0.5), 1.0, 0.5)["setpoint_rad"] == 1.0
    assert analysis.lockstep_step({**settings, "duration": 0.51}, (0.0, 0.5), 1.0, 0.5) is None
