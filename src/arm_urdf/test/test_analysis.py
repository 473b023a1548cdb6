"""What the report of an arm from a URDF states (arm_urdf.analysis): each link's errors, each motor's held
currents and time at its limit, each spring's twist, over the window, on a run set by hand."""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mcap")

from arm_analysis.recording import NotAnalysable  # noqa: E402
from arm_urdf import analysis  # noqa: E402
from urdf_runs import FakeRecording, synthetic  # noqa: E402


def test_signed_extreme_keeps_the_sign_of_the_largest_magnitude():
    assert analysis.signed_extreme(np.array([0.5, -2.0, 1.5])) == -2.0
    assert analysis.signed_extreme(np.array([np.nan, 3.0, -1.0, np.inf])) == 3.0
    assert math.isnan(analysis.signed_extreme(np.array([np.nan])))
    assert math.isnan(analysis.signed_extreme(np.array([])))


def test_the_link_errors_over_the_samples_that_have_a_reference():
    run = synthetic()
    errors = analysis.link_errors(run, np.ones(5, dtype=bool))
    assert list(errors) == ["l1", "l2"]                                  # links only, not the rotor
    e1 = np.array([0.0, -0.1, -0.05, 0.0])                               # t = 0.2 has no reference
    assert errors["l1"]["max_abs"] == pytest.approx(0.1, rel=1e-12)
    assert errors["l1"]["signed"] == pytest.approx(-0.1, rel=1e-12)
    assert errors["l1"]["rms"] == pytest.approx(np.sqrt(np.mean(e1 ** 2)), rel=1e-12)
    assert errors["l1"]["final"] == 0.0
    assert errors["l2"] == pytest.approx({"max_abs": 0.2, "signed": 0.2, "rms": np.sqrt(0.06 / 5), "final": 0.0})
    none = analysis.link_errors(run, np.array([False, False, True, False, False]))["l1"]
    assert all(math.isnan(none[k]) for k in ("max_abs", "signed", "rms", "final"))


def test_the_motor_currents_held_over_each_step():
    """The last sample's current is held over no step: the peak and the RMS leave it out."""
    run = synthetic()
    currents = analysis.motor_currents(run, np.ones(5, dtype=bool), np.full(2, math.inf))
    m1 = np.array([1.0, 3.0, -4.0, 2.0])
    assert currents["m1"]["peak_abs"] == 4.0
    assert currents["m1"]["rms"] == pytest.approx(np.sqrt(np.sum(m1 ** 2 * 0.1) / 0.4), rel=1e-12)
    assert currents["m1"]["at_limit_s"] == 0.0 and currents["m2"]["peak_abs"] == 2.0
    limited = analysis.motor_currents(run, np.ones(5, dtype=bool), np.full(2, 3.0))
    assert limited["m1"]["at_limit_s"] == pytest.approx(0.2)            # |3| and |−4| reach 3 A
    assert limited["m2"]["at_limit_s"] == 0.0
    one = analysis.motor_currents(run, np.array([True, False, False, False, False]), np.full(2, 1.0))["m1"]
    assert math.isnan(one["peak_abs"]) and math.isnan(one["rms"]) and one["at_limit_s"] == 0.0


def test_the_spring_twist_of_each_rotor_against_its_link():
    run = synthetic()
    assert analysis.spring_twists(run, np.ones(5, dtype=bool), {"m2": "l2"}) == pytest.approx({"m2": 0.3})
    assert analysis.spring_twists(run, np.array([1, 1, 0, 0, 0], dtype=bool), {"m2": "l2"}) == \
        pytest.approx({"m2": 0.1})
    assert analysis.spring_twists(run, np.ones(5, dtype=bool), {"m1": "l1", "m2": "nowhere"}) == {}


def test_the_window_is_the_asked_for_else_the_recordings_else_the_run_clipped_to_the_run():
    run = synthetic()
    window, mask = analysis._window(run, None)
    assert window == (0.0, 0.4) and mask.all()
    window, mask = analysis._window(run, (0.1 + 5e-10, 9.0))              # a stamp within 1 ns is in
    assert window == (0.1 + 5e-10, 0.4) and mask.tolist() == [False, True, True, True, True]
    window, mask = analysis._window(synthetic(FakeRecording(window=(-1.0, 0.3 - 5e-10))), None)
    assert window == (0.0, 0.3 - 5e-10) and mask.tolist() == [True, True, True, True, False]
    with pytest.raises(NotAnalysable, match=r"^bags/run: fewer than two states in the window \[0.35, 0.4\] s$"):
        analysis._window(run, (0.35, 1.0))
    assert analysis._window(run, (0.3, 0.4))[1].sum() == 2


def test_the_report_of_a_run_from_what_the_recording_says():
    rec = FakeRecording(design={"law": "pd_gravity", "motor_links": {"m2": "l2"}},
                        sim={"steps": "4", "wall_s": "0.5", "steps_per_s": "8", "stale": "1", "retransmits": "2",
                             "exit_code": "0"},
                        driver={"rejected": "3", "saturated": "4"}, limit="3.0")
    rep = analysis.analyse(synthetic(rec), window=(0.0, 0.4))
    assert (rep["scenario"], rep["system"], rep["urdf"], rep["controller"]) == ("urdf-hold", "urdf", "my.urdf",
                                                                                "pd_gravity")
    assert rep["window"] == [0.0, 0.4] and rep["samples"] == 5 and rep["settings"] == {"Ts": 0.1, "duration": 0.4}
    assert rep["currents"]["m1"]["at_limit_s"] == pytest.approx(0.2) and rep["spring_twist"] == pytest.approx(
        {"m2": 0.3})
    assert (rep["steps"], rep["wall_s"], rep["steps_per_s"]) == (4, 0.5, 8.0)
    assert rep["counts"] == {"rejected": 3, "saturated": 4, "stale": 1, "retransmits": 2}
    assert rep["sim_exit_code"] == 0 and rep["sim_message"] == "sim ended"
    assert rep["truncated"] is False and rep["design"] == rec.design


def test_a_report_without_status_or_design():
    rep = analysis.analyse(synthetic())
    assert rep["controller"] == "unknown" and rep["spring_twist"] == {} and rep["design"] == {}
    assert rep["steps"] == 4 and math.isnan(rep["wall_s"]) and math.isnan(rep["steps_per_s"])
    assert rep["counts"] == {"rejected": 0, "saturated": 0, "stale": 0, "retransmits": 0}
    assert rep["sim_exit_code"] is None and rep["currents"]["m1"]["at_limit_s"] == 0.0


def test_each_motors_limit_is_its_own_under_the_common_one():
    assert analysis.motor_limits({"current_limit": 5.0, "motor_current_limit": [2.0, math.inf]}, ("a", "b")).tolist() \
        == [2.0, 5.0]
    assert analysis.motor_limits({"current_limit": 3.0}, ("a", "b")).tolist() == [3.0, 3.0]
    assert analysis.motor_limits({}, ("a",)).tolist() == [math.inf]


def test_the_time_at_the_limit_counts_each_motor_against_its_own_limit():
    """Five steps of 1 ms; motor a at its 2 A for the first two, b never at its 5 A (4 A); c has none."""
    t = np.arange(6) * 1e-3
    current = np.array([[2.0, 4.0, 9.0], [-2.0, 4.0, 9.0], [1.0, -4.0, 9.0], [0.0, 4.0, 9.0], [1.5, 4.0, 9.0],
                        [np.nan] * 3])
    run = analysis.UrdfRun(t, np.zeros((6, 3)), np.zeros((6, 3)), current, ("a", "b", "c"), ("a", "b", "c"), 0, None)
    out = analysis.motor_currents(run, np.ones(6, bool), np.array([2.0, 5.0, math.inf]))
    assert out["a"]["at_limit_s"] == pytest.approx(2e-3) and out["b"]["at_limit_s"] == 0.0
    assert out["c"]["at_limit_s"] == 0.0 and out["a"]["peak_abs"] == 2.0 and out["b"]["peak_abs"] == 4.0


# --- what it reads of a recording the stack wrote ---------------------------------------------------------------

@pytest.fixture(scope="module")
def twin(tmp_path_factory):
    """(the bag's folder, the urdf twin's run it holds): the elastic flex1 arm, one link and its rotor."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("rosbags.typesys")
    from urdf_runs import SETTINGS, write_twin_bag
    folder = tmp_path_factory.mktemp("urdf_analysis") / "run"
    return folder, write_twin_bag(folder, SETTINGS)


def test_a_recording_gives_the_states_reference_and_held_currents_by_stamp(twin):
    from arm_analysis import load
    folder, run = twin
    got = analysis.from_recording(load(folder))
    assert got.joints == ("link", "motor") and got.motors == ("motor",) and got.links == 1
    np.testing.assert_allclose(got.t, run.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.position[:, 0], run.x[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(got.reference[:, 0], run.extra["x_ref"][:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(got.current[:-1, 0], run.current[:, 0], rtol=0, atol=1e-15)
    assert np.isnan(got.current[-1, 0])                 # no current after the last state
    rep = analysis.analyse(got)
    assert list(rep) == ["scenario", "system", "urdf", "controller", "settings", "window", "errors", "currents",
                         "spring_twist", "design", "steps", "wall_s", "steps_per_s", "counts", "sim_exit_code",
                         "sim_message", "truncated", "truncation_reason", "samples"]
    assert rep["urdf"] == "flex1" and rep["steps"] == len(run.t) - 1 and rep["truncation_reason"] == ""


def test_a_recording_without_reference_or_currents_reads_them_as_nan(twin):
    from arm_analysis import load
    folder, _ = twin
    rec = load(folder)
    for topic in ("/arm/reference", "/arm/motor_current"):
        rec.raw.pop(topic)
    got = analysis.from_recording(rec)
    assert np.isnan(got.reference).all() and np.isnan(got.current).all() and got.current.shape == (len(got.t), 1)
    rec.run_info["nodes"]["current_driver"]["motors"] = ""      # no motors: every published joint a link
    assert analysis.from_recording(rec).links == 2 and analysis.from_recording(rec).current.shape == (len(got.t), 0)


def test_a_recording_without_states_is_refused_in_one_line():
    from pathlib import Path
    from arm_analysis.recording import Recording
    with pytest.raises(NotAnalysable, match=r"^bags/x: no /joint_states in the recording \(did the run start\? "
                                            r"see its run/logs\)$"):
        analysis.from_recording(Recording(Path("bags/x")))


def test_the_windows_edges_hold_a_stamp_within_a_nanosecond_and_no_more():
    run = synthetic()
    assert analysis._window(run, (0.1 - 1.5e-9, 0.3 + 1.5e-9))[1].tolist() == [False, True, True, True, False]
    assert analysis._window(run, (0.1 + 1e-9 - 1e-12, 0.3 - 1e-9 + 1e-12))[1].tolist() == \
        [False, True, True, True, False]
    assert analysis._window(run, (0.1 + 1.5e-9, 0.4))[1].tolist() == [False, False, True, True, True]
    assert analysis._window(run, (0.0, 0.3 - 1.5e-9))[1].tolist() == [True, True, True, False, False]


def test_one_state_in_the_window_holds_no_current_and_two_hold_one_step():
    run = synthetic()
    one = analysis.motor_currents(run, np.array([False, True, False, False, False]), np.full(2, math.inf))["m1"]
    assert math.isnan(one["peak_abs"]) and math.isnan(one["rms"])
    two = analysis.motor_currents(run, np.array([False, True, True, False, False]), np.full(2, math.inf))["m1"]
    assert two["peak_abs"] == 3.0 and two["rms"] == pytest.approx(3.0)
