"""flex2's reading of a recording (arm_flex2.analysis): states and references paired by stamp, the errors in the
published tables' reading e = x − x̃, the window statistic of Tables 3–7, and the report of one run."""
import math

import numpy as np
import pytest

from arm_analysis.recording import NotAnalysable
from arm_flex2 import analysis
from arm_flex2.analysis import Flex2Recording, analyse, compare, windowed_extremes

POINT = np.array([math.pi / 3, 0, math.pi / 2, 0, math.pi / 3, 0, math.pi / 2, 0])


def test_the_errors_are_read_as_x_minus_the_reference_the_tables_sign():
    """docs/flex2-model.md: with the printed e = x̃ − x every Table 3 entry has the wrong sign."""
    assert analysis.ERROR_READING == "x - x_ref" and analysis.ERROR_SIGN == 1.0
    assert analysis.ERROR_NAMES == ("e1", "e2", "e3", "e4", "e5", "e6", "e7", "e8")
    assert analysis.POSITION_ERRORS == ("e1", "e3", "e5", "e7") and analysis.POSITION_COLUMNS == (0, 2, 4, 6)
    rec = Flex2Recording(np.zeros(1), np.arange(8.0)[None, :], np.ones((1, 8)), np.zeros((1, 2)), {}, [], None,
                         False, "", 0)
    assert np.array_equal(rec.errors, np.arange(8.0)[None, :] - 1.0)


def test_windowed_extremes_keep_the_sign_of_the_largest_sample_in_the_window():
    t = np.linspace(0, 20, 2001)
    e = np.zeros((len(t), 8))
    e[:, 0] = np.where(t < 15, 5.0, -0.3 + 0.01 * (t - 15))    # large before the window
    e[:, 2] = 0.2 * np.sin(t)
    out = windowed_extremes(t, e, (15.0, 20.0))
    assert out["e1"] == {"max_abs": pytest.approx(0.3), "signed": pytest.approx(-0.3)}
    assert out["e3"]["signed"] == pytest.approx(0.2 * np.sin(t[(t >= 15)])[np.argmax(np.abs(np.sin(t[t >= 15])))])
    row = compare(out, {"e1": -0.25})["e1"]
    assert row["relative_difference"] == pytest.approx(-0.2) and row["same_sign"]


def test_the_window_holds_its_edges_within_a_nanosecond_and_nothing_outside():
    t = np.array([0.9999999995, 1.0, 1.5, 2.0, 2.0000000005, 2.1])
    e = np.zeros((6, 8))
    e[:, 1] = [-9.0, 1.0, -2.0, 3.0, -4.0, 9.0]     # the edges' neighbours within 1e-9 s count, 2.1 s does not
    out = windowed_extremes(t, e, (1.0, 2.0))
    assert out["e2"] == {"max_abs": 9.0, "signed": -9.0} and out["e1"] == {"max_abs": 0.0, "signed": 0.0}
    assert windowed_extremes(t[1:], e[1:], (1.0, 2.0))["e2"]["signed"] == -4.0
    assert list(out) == list(analysis.ERROR_NAMES)


def test_a_window_without_samples_is_refused_naming_the_span():
    with pytest.raises(NotAnalysable, match=r"^no samples in the window \[15.0, 20.0\] s \(recording spans "
                                            r"0\.000–2\.000 s\)$"):
        windowed_extremes(np.array([0.0, 2.0]), np.zeros((2, 8)), (15.0, 20.0))
    with pytest.raises(NotAnalysable, match=r"spans nan–nan s"):
        windowed_extremes(np.zeros(0), np.zeros((0, 8)), (15.0, 20.0))


def test_ours_beside_the_published_value():
    errors = {"e1": {"signed": 0.0202}, "e3": {"signed": -0.001}, "e2": {"signed": 1e-6}}
    out = compare(errors, {"e1": 0.02, "e3": 0.002, "e2": 0.0})
    assert out["e1"] == {"published": 0.02, "ours": 0.0202, "relative_difference": pytest.approx(0.01),
                         "same_sign": True}
    assert out["e3"]["relative_difference"] == pytest.approx(-1.5) and out["e3"]["same_sign"] is False
    assert math.isnan(out["e2"]["relative_difference"])        # a published zero has no relative difference
    assert out["e2"]["same_sign"] is False


def states(n=11, Ts_ns=100_000_000):
    """n states 0.1 s apart: x = x̃ + a known offset per state entry."""
    t_ns = np.arange(n) * Ts_ns
    x = POINT + np.outer(np.linspace(1.0, 0.5, n), np.arange(1, 9) * 1e-3)
    return t_ns, x


def test_a_recording_is_read_at_the_stamps_state_and_reference_share(make_recording):
    t_ns, x = states()
    x_ref = np.tile(POINT, (8, 1)) + 0.5
    effort = np.column_stack([np.zeros(11), np.zeros(11), np.arange(11.0), -np.arange(11.0)])
    run_info = {"scenario": "flex2-point", "settings": {"k_t": 0.8}}
    rec = analysis.from_recording(make_recording(t_ns, x, x_ref, t_ns[2:10], effort, run_info, [{"name": "sim"}],
                                                 {"K": [1]}))
    assert np.array_equal(rec.t, t_ns[2:10] / 1e9)
    assert np.array_equal(rec.x, x[2:10]) and np.array_equal(rec.x_ref, x_ref)
    assert np.array_equal(rec.motor_torque, effort[2:10, 2:])
    assert rec.run_info == run_info and rec.design == {"K": [1]} and rec.diagnostics == [{"name": "sim"}]
    assert (rec.truncated, rec.truncation_reason, rec.duplicates, rec.drive, rec.loop) == (False, "", 0, None, None)
    assert str(rec.path) == "/nowhere/run"


def test_a_recording_without_a_reference_has_no_paired_state_and_no_report(make_recording):
    t_ns, x = states()
    rec = analysis.from_recording(make_recording(t_ns, x))
    assert rec.t.shape == (0,) and rec.x.shape == (0, 8) and rec.x_ref.shape == (0, 8)
    with pytest.raises(NotAnalysable, match=r"^/nowhere/run: no state with a matching reference was recorded$"):
        analyse(rec)


def test_a_recording_without_states_is_refused(make_recording):
    rec = make_recording([0], np.zeros((1, 8)))
    rec.raw.pop("/joint_states")
    with pytest.raises(NotAnalysable, match=r"^/nowhere/run: no /joint_states in the recording$"):
        analysis.from_recording(rec)


def test_a_repeated_state_counts_once_and_the_first_copy_is_read(make_recording):
    from arm_common.cdr import encode_joint_state
    t_ns, x = states(3)
    rec = make_recording(t_ns, x, np.tile(POINT, (3, 1)))
    rec.raw["/joint_states"].insert(2, encode_joint_state(int(t_ns[1]), ("link1", "link2", "motor1", "motor2"),
                                                          -x[1, 0::2], x[1, 1::2], np.zeros(4)))
    read = analysis.from_recording(rec)
    assert read.duplicates == 1 and np.array_equal(read.x, x)


def test_the_bag_of_known_contents_reads_as_written(tmp_path):
    pytest.importorskip("mcap")
    from known_bags import DESIGN, N, RUN_INFO, TS_NS, expected, write_bag
    write_bag(tmp_path / "bag")
    rec = analysis.load_recording(tmp_path / "bag")
    e = expected()
    x = np.empty((N, 8))
    x[:, 0::2], x[:, 1::2] = e["position"], e["velocity"]
    assert np.array_equal(rec.t, np.arange(1, N) * TS_NS / 1e9)          # the reference lacks stamp 0
    assert np.array_equal(rec.x, x[1:]) and np.array_equal(rec.x_ref, e["x_ref"][1:])
    assert np.array_equal(rec.motor_torque, e["effort"][1:, 2:]) and rec.duplicates == 1
    assert rec.design == DESIGN and rec.run_info["settings"] == RUN_INFO["settings"]


def synthetic(n=2001, offset=0.0, settings=None, diagnostics=(), window=(15.0, 20.0), duration=20.0):
    t = np.linspace(0, duration, n)
    x_ref = np.tile(POINT, (n, 1))
    x = x_ref + np.outer(np.exp(-t), np.arange(1, 9)) * 1e-2
    x[:, 0] += offset
    torque = np.column_stack([np.linspace(800.0, 80.0, n), np.full(n, -400.0)])
    info = {"scenario": "flex2-point", "window": list(window),
            "settings": {"controller": "pd", "k_t": 0.8, **(settings or {})}}
    return Flex2Recording(t, x, x_ref, torque, info, list(diagnostics), {"gains": "published"}, False, "", 3)


def test_the_report_of_a_run_is_its_window_errors_currents_and_counts():
    diagnostics = [{"name": "sim", "message": "first", "values": {"steps": "7"}},
                   {"name": "current_driver", "message": "", "values": {"rejected": "4", "saturated": "5"}},
                   {"name": "sim", "message": "run complete", "values": {"steps": "2000", "wall_s": "3.5",
                                                                          "steps_per_s": "571.4", "stale": "1",
                                                                          "retransmits": "2", "exit_code": "0"}}]
    rec = synthetic(offset=0.02, diagnostics=diagnostics)
    report = analyse(rec)
    mask = rec.t >= 15.0
    assert report["window"] == [15.0, 20.0] and report["window_note"] == ""
    assert report["errors"]["e1"]["signed"] == rec.errors[mask, 0].max()      # decaying: the window's first sample
    assert report["errors"]["e1"] == windowed_extremes(rec.t, rec.errors, (15.0, 20.0))["e1"]
    assert report["currents"]["peak_abs_A"] == [1000.0, 500.0]                 # 800 N·m / k_t, |−400| / k_t
    assert report["currents"]["steady_A"] == [100.0, -500.0]
    assert report["counts"] == {"rejected": 4, "stale": 1, "retransmits": 2, "duplicate_states": 3, "saturated": 5}
    assert (report["steps"], report["wall_s"], report["steps_per_s"]) == (2000, 3.5, 571.4)
    assert report["sim_exit_code"] == 0 and report["sim_message"] == "run complete"
    assert (report["scenario"], report["system"], report["controller"]) == ("flex2-point", "flex2", "pd")
    assert report["error_definition"] == "x - x_ref" and report["design"] == {"gains": "published"}
    assert report["samples"] == 2001 and report["truncated"] is False and report["parameter_changes"] == []
    assert "published" not in report and "drive" not in report and "realtime" not in report
    assert report["whole_run"]["peak_abs"] == {"e1": pytest.approx(0.03), "e3": pytest.approx(0.03),
                                               "e5": pytest.approx(0.05), "e7": pytest.approx(0.07)}
    assert report["whole_run"]["rms"]["e5"] == pytest.approx(np.sqrt(np.mean(rec.errors[:, 4] ** 2)))


def test_without_diagnostics_the_counts_are_zero_and_the_times_unknown():
    rec = synthetic(settings={"plant.k_t": 0.4})
    report = analyse(rec, (1.0, 2.0))
    assert report["window"] == [1.0, 2.0] and report["steps"] == 2000
    assert math.isnan(report["wall_s"]) and math.isnan(report["steps_per_s"]) and report["sim_exit_code"] is None
    assert report["counts"] == {"rejected": 0, "stale": 0, "retransmits": 0, "duplicate_states": 3, "saturated": 0}
    assert report["currents"]["peak_abs_A"] == [2000.0, 1000.0]               # the simulated motors' k_t
    assert report["sim_message"] == "" and "published" not in report


def test_the_published_column_is_set_beside_ours():
    report = analyse(synthetic(offset=0.02), published={"e1": 0.02})
    assert report["published"]["e1"]["published"] == 0.02
    assert report["published"]["e1"]["ours"] == report["errors"]["e1"]["signed"]


def test_a_run_shorter_than_the_window_is_read_over_its_last_quarter_and_not_compared():
    rec = synthetic(n=201, duration=2.0, offset=0.02)
    report = analyse(rec, published={"e1": 0.02})
    assert report["window"] == [1.5, 2.0]
    assert report["window_note"] == "the run ends at 2 s, before the window [15.0, 20.0]: last quarter used"
    assert "published" not in report
    assert analyse(rec, (1.0, 9.0))["window"] == [1.0, 2.0]                   # cut at the run's end


def test_a_run_without_a_window_is_read_over_all_of_it():
    rec = synthetic(n=101, duration=1.0)
    rec.run_info.pop("window")
    assert analyse(rec)["window"] == [0.0, 1.0]


def test_a_run_beside_its_twin():
    from arm_common.scenarios import load
    from arm_common.system import simulate
    settings = load("flex2-point").with_overrides({"controller": "pd", "duration": 0.05}).settings
    twin = simulate("flex2", settings)
    e_twin = twin.x - twin.extra["x_ref"]
    rec = Flex2Recording(twin.t, twin.x + 1e-3, twin.extra["x_ref"], np.zeros((len(twin.t), 2)), {}, [], None,
                         False, "", 0)
    rows = analysis.twin_comparison(rec, settings, (0.02, 0.05))
    assert list(rows) == ["e1", "e3", "e5", "e7"]
    theirs = windowed_extremes(twin.t, e_twin, (0.02, 0.05))["e3"]["signed"]
    assert rows["e3"]["twin"] == theirs and rows["e3"]["run"] == pytest.approx(theirs + 1e-3, abs=1e-15)
    assert rows["e3"]["difference"] == rows["e3"]["run"] - rows["e3"]["twin"]
    assert rows["e5"]["rms_twin"] == pytest.approx(np.sqrt(np.mean(e_twin[:, 4] ** 2)))
    assert rows["e5"]["rms_run"] == pytest.approx(np.sqrt(np.mean((e_twin[:, 4] + 1e-3) ** 2)))
    assert analysis.twin_run(settings) is analysis.twin_run(dict(settings))   # one twin per settings
    assert analysis.twin_comparison(rec, settings, (0.06, 0.07)) is None      # the twin ends before the window
    table = analysis.twin_table(rows, "this run", "its twin").splitlines()
    assert table[0] == "| error | this run | its twin | difference | RMS, this run | RMS, its twin |"
    assert table[1] == "|---|---|---|---|---|---|" and len(table) == 6
    r = rows["e1"]
    assert table[2] == (f"| e1 | {r['run']:.6g} | {r['twin']:.6g} | {r['difference']:+.3g} | {r['rms_run']:.4g} "
                        f"| {r['rms_twin']:.4g} |")


def test_no_twin_for_settings_that_cannot_run_or_that_diverge():
    from arm_common.scenarios import load
    assert analysis.twin_run({"controller": "pd", "reference": "nowhere"}) is None
    diverging = load("flex2-point").with_overrides({"controller": "pd", "command": "zoh", "Ts": 5e-4, "substeps": 1,
                                                    "duration": 2.0}).settings
    assert analysis.twin_run(diverging) is None
    too_long = load("flex2-point").with_overrides({"controller": "pd",
                                                   "duration": analysis.LONGEST_TWIN_S + 1}).settings
    assert analysis.twin_run(too_long) is None          # None at once: the hour's twin is never run


def test_a_drive_and_a_real_time_loop_are_read_and_set_beside_their_twins(make_recording):
    from arm_analysis import drive as drive_analysis, loop_timing
    from arm_common.cdr import encode_joint_state
    from arm_common.scenarios import load
    from arm_common.system import simulate
    from arm_motor_drive.electrical import PERIOD_QUANTITIES
    settings = load("flex2-point").with_overrides({"controller": "pd", "duration": 0.05, "command": "zoh",
                                                   "gains": "dlqr", "variant": "physical", "Ts": 0.002,
                                                   "current_limit": 3.5, "mode": "electrical"}).settings
    ideal = simulate("flex2", {**settings, "mode": "ideal"})
    t_ns = np.round(ideal.t * 1e9).astype(np.int64)
    names = [f"{q}/{m}" for q in PERIOD_QUANTITIES for m in ("motor1", "motor2")]
    drive = [encode_joint_state(int(t), names, effort=np.full(len(names), k + 1.0)) for k, t in enumerate(t_ns)]
    timing = [encode_joint_state(int(t), ("latency_s", "tick_late_s", "period_s", "held"),
                                 effort=[1e-4, 1e-5, 1e-3, k % 2]) for k, t in enumerate(t_ns)]
    rec = analysis.from_recording(make_recording(
        t_ns, ideal.x, ideal.extra["x_ref"], run_info={"settings": settings, "window": [0.02, 0.05]},
        extra={"/arm/drive": ("sensor_msgs/msg/JointState", drive),
               "/arm/loop_timing": ("sensor_msgs/msg/JointState", timing)}))
    assert rec.drive.motors == ["motor1", "motor2"] and len(rec.drive.t) == len(t_ns) - 1   # the last starts none
    assert np.array_equal(rec.loop.held, np.arange(len(t_ns)) % 2 == 1)
    report = analyse(rec)
    Ts = settings["Ts"]
    assert Ts == 0.002 and report["drive"] == {**drive_analysis.drive_report(rec.drive, Ts, 3.5),
                                               "ideal": report["drive"]["ideal"]}
    assert report["drive"]["current_limited_s"][0] > 0                       # the run's own limit and step
    # The run is the ideal twin itself: beside the twin of mode=ideal, every difference is zero.
    assert all(row["difference"] == 0.0 for row in report["drive"]["ideal"].values())
    assert report["realtime"] == {**loop_timing.timing_report(rec.loop, Ts, []),
                                  "lockstep": report["realtime"]["lockstep"]}
    # Beside the lockstep twin of its own settings (the electrical drive): not the ideal run it is here.
    electrical = simulate("flex2", settings)
    theirs = windowed_extremes(electrical.t, electrical.x - electrical.extra["x_ref"], (0.02, 0.05))
    assert report["realtime"]["lockstep"]["e1"]["twin"] == theirs["e1"]["signed"]
    assert report["realtime"]["lockstep"]["e1"]["difference"] != 0.0


def test_the_window_edges_slack_is_one_nanosecond_exactly():
    t = np.array([1.0 - 1.5e-9, 1.0 - 1e-9, 1.5, 2.0 + 1e-9, 2.0 + 1.5e-9])
    e = np.zeros((5, 8))
    e[:, 0] = [9.0, -1.0, 0.5, -2.0, 8.0]
    assert windowed_extremes(t, e, (1.0, 2.0))["e1"]["signed"] == -2.0
    assert windowed_extremes(t[:2], e[:2], (1.0, 2.0))["e1"]["signed"] == -1.0
    with pytest.raises(NotAnalysable, match=r"recording spans 0\.000–3\.000 s\)$"):
        windowed_extremes(np.array([0.0, 1.0, 3.0]), np.zeros((3, 8)), (15.0, 20.0))


def test_a_window_that_starts_at_the_runs_end_is_its_last_quarter():
    assert analysis.analysis_window({"window": [5.0, 9.0]}, 0.0, 5.0) == (
        (3.75, 5.0), "the run ends at 5 s, before the window [5.0, 9.0]: last quarter used")
    assert analysis.analysis_window({}, 0.5, 5.0) == ((0.5, 5.0), "")
    assert analysis.analysis_window({"window": [1.0, 9.0]}, 0.0, 5.0, (2.0, 3.0)) == ((2.0, 3.0), "")


def test_a_reports_description_and_its_defaults():
    rec = synthetic(n=11, duration=1.0, diagnostics=[{"name": "sim", "message": "m", "values": {"steps": "99"}}])
    changes = [{"step": 3, "name": "lqr_pid.Kp", "value": 1.0}]
    rec.run_info["parameter_changes"] = changes
    report = analyse(rec, (0.0, 1.0))
    assert report["steps"] == 99 and report["sim_exit_code"] == -1          # a sim status without its exit code
    assert report["parameter_changes"] == changes and report["settings"] == rec.run_info["settings"]
    assert report["truncation_reason"] == "" and report["currents"]["note"] == (
        "motor current at the start of each step; in policy mode the drive's current varies within the step")
    bare = analyse(Flex2Recording(rec.t, rec.x, rec.x_ref, rec.motor_torque, {}, [], None, False, "", 0))
    assert (bare["scenario"], bare["controller"], bare["settings"]) == ("unknown", "unknown", {})
    assert bare["steps"] == 10 and bare["sim_exit_code"] is None


def twin_settings(**overrides):
    from arm_common.scenarios import load
    return load("flex2-point").with_overrides({"controller": "pd", "duration": 0.05, **overrides}).settings


def test_a_twin_that_reaches_the_window_is_compared_and_one_that_cannot_run_is_not():
    settings = twin_settings()
    twin = analysis.twin_run(settings)
    rec = Flex2Recording(twin.t, twin.x, twin.extra["x_ref"], np.zeros((len(twin.t), 2)), {}, [], None, False, "", 0)
    assert twin.t[-1] == 0.05
    at_its_end = analysis.twin_comparison(rec, settings, (0.05, 0.06))     # the twin's last state is in it
    assert at_its_end is not None and at_its_end["e1"]["difference"] == 0.0
    assert analysis.twin_comparison(rec, settings, (0.04, 0.07)) is not None   # reaches it, ends inside
    assert analysis.twin_comparison(rec, {"controller": "pd", "reference": "nowhere"}, (0.0, 0.05)) is None
    reordered = dict(reversed(list(settings.items())))
    assert analysis.twin_run(reordered) is twin                              # one twin per settings, any order


def test_the_longest_twin_is_run_and_a_longer_one_is_not(monkeypatch):
    monkeypatch.setattr(analysis, "LONGEST_TWIN_S", 0.04)
    assert analysis.twin_run(twin_settings(duration=0.04)) is not None
    assert analysis.twin_run(twin_settings(duration=0.041)) is None
    no_duration = {k: v for k, v in twin_settings(Ts=0.005).items() if k != "duration"}
    monkeypatch.setattr(analysis, "LONGEST_TWIN_S", 0.5)
    assert analysis.twin_run(no_duration) is not None                      # the scenario's own duration runs
