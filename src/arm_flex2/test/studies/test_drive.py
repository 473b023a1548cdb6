"""The flex2-drive sweep's comparison, from reports shaped as `arm run` writes them."""
import math

import numpy as np
import pytest

from arm_flex2.studies.drive import SWEEP, comparison_rows, comparison_table


def report(e1, drive=None):
    errors = {e: {"signed": v, "max_abs": abs(v)} for e, v in zip(("e1", "e3", "e5", "e7"), (e1, 0.5, -0.2, 0.1))}
    rep = {"errors": errors, "whole_run": {"peak_abs": {"e1": 1.0}, "rms": {"e1": 0.1}},
           "currents": {"peak_abs_A": [90.0, 140.0]}, "sim_exit_code": 0}
    if drive:
        rep["drive"] = {"tracking_error_rms_A": [0.1, 0.2], "voltage_saturated_s": drive,
                        "energy_drawn_J": [1e4, 1.5e3]}
    return rep


def test_each_run_is_compared_with_the_ideal_run_of_its_controller():
    rows = {r["run"]: r for r in comparison_rows({"pd_ff_ideal": report(0.002), "pd_ff_low": report(0.003, [1.0, 0.4]),
                                                  "pd_ideal": report(-0.004), "pd_generous": report(-0.004, [0, 0])})}
    assert rows["pd_ff_low"]["window_diff_pct"]["e1"] == pytest.approx(50.0)
    assert rows["pd_generous"]["window_diff_pct"]["e1"] == 0.0 and rows["pd_ff_low"]["controller"] == "pd_ff"
    table = comparison_table(list(rows.values()))
    assert "| pd_ff_low | 0.003 |" in table and "+50" in table and "1 / 0.4" in table


def test_runs_cover_table3_and_the_sampled_design():
    names = [r.name for r in SWEEP.runs({})]
    assert names == ["table3_pd_ideal", "table3_pd_generous", "table3_pd_ff_ideal", "table3_pd_ff_generous",
                     "table3_pd_ff_default", "table3_pid_ff_ideal", "table3_pid_ff_generous",
                     "pd_ideal", "pd_generous", "pd_ff_ideal", "pd_ff_generous", "pd_ff_default", "pd_ff_low",
                     "pd_ff_starved", "pd_ff_switching"]
    runs = {r.name: r.overrides for r in SWEEP.runs({"duration": 2})}
    assert runs["pd_ff_low"]["V_s"] == 30.0 and runs["pd_ff_low"]["command"] == "zoh" and runs["pd_ff_low"]["duration"] == 2
    # Table 3 keeps the published gains and model (the scenario's), sampled fast enough for them.
    t3 = runs["table3_pid_ff_generous"]
    assert "gains" not in t3 and "variant" not in t3 and t3["Ts"] == 1e-4 and t3["bandwidth_hz"] <= t3["pwm_hz"] / 4
    assert not math.isinf(t3["V_s"])


def test_published_column_is_the_largest_relative_difference():
    rep = report(0.002)
    rep["published"] = {"e1": {"relative_difference": 0.01}, "e3": {"relative_difference": -0.03},
                        "e2": {"relative_difference": 2.5}}    # velocity errors compare by order only
    row = comparison_rows({"table3_pd_ideal": rep})[0]
    assert row["published_diff_pct"] == pytest.approx(3.0)
    assert comparison_table([row], published=True).rstrip().endswith("| 3 |")


def test_the_drives_and_families_are_the_ones_the_study_describes():
    from arm_flex2.studies import drive
    assert drive.DRIVES == {"ideal": {"mode": "ideal"}, "generous": {"mode": "electrical", "V_s": 1e9},
                            "default": {"mode": "electrical"}, "low": {"mode": "electrical", "V_s": 30.0},
                            "starved": {"mode": "electrical", "V_s": 15.0}, "switching": {"mode": "switching"}}
    assert drive.FAST_LOOP == {"pwm_hz": 2e5, "bandwidth_hz": 5e4}
    assert drive.TABLE3 == {"command": "zoh", "Ts": 1e-4, "compose": True}
    assert drive.SAMPLED == {"command": "zoh", "gains": "dlqr", "variant": "physical", "feedforward": "physical",
                             "Ts": 0.001, "compose": True}
    assert drive.run_name("pd_ff", "low") == "pd_ff_low"


def test_every_run_is_flex2_point_with_its_drive_its_family_and_the_users_settings():
    runs = {r.name: r for r in SWEEP.runs({"duration": 2.0, "V_s": 20.0})}
    assert {r.scenario for r in runs.values()} == {"flex2-point"}
    assert runs["table3_pd_generous"].overrides == {"command": "zoh", "Ts": 1e-4, "compose": True,
                                                    "mode": "electrical", "V_s": 20.0, "pwm_hz": 2e5,
                                                    "bandwidth_hz": 5e4, "controller": "pd", "duration": 2.0}
    assert runs["pd_ff_switching"].overrides == {"command": "zoh", "gains": "dlqr", "variant": "physical",
                                                 "feedforward": "physical", "Ts": 0.001, "compose": True,
                                                 "mode": "switching", "controller": "pd_ff", "duration": 2.0,
                                                 "V_s": 20.0}
    assert "pwm_hz" not in runs["pd_generous"].overrides and runs["pd_generous"].overrides["V_s"] == 20.0


def test_a_row_holds_the_runs_numbers_and_the_difference_from_its_ideal_run():
    rows = comparison_rows({"pd_ff_ideal": report(0.002), "pd_ff_low": report(0.003, [1.0, 0.4]),
                            "pd_ideal": report(0.0)})
    low = next(r for r in rows if r["run"] == "pd_ff_low")
    assert low == {"run": "pd_ff_low", "controller": "pd_ff", "drive": "low",
                   "window": {"e1": 0.003, "e3": 0.5, "e5": -0.2, "e7": 0.1},
                   "window_diff_pct": {"e1": pytest.approx(50.0), "e3": 0.0, "e5": 0.0, "e7": 0.0},
                   "peak_e1": 1.0, "rms_e1": 0.1, "peak_current_A": [90.0, 140.0], "tracking_rms_A": [0.1, 0.2],
                   "v_saturated_s": [1.0, 0.4], "energy_drawn_J": [1e4, 1.5e3], "published_diff_pct": None,
                   "exit_code": 0}
    ideal = next(r for r in rows if r["run"] == "pd_ideal")
    assert math.isnan(ideal["window_diff_pct"]["e1"]) and ideal["window_diff_pct"]["e3"] == 0.0  # ideal e1 = 0
    assert ideal["tracking_rms_A"] is None and ideal["v_saturated_s"] is None and ideal["energy_drawn_J"] is None
    alone = comparison_rows({"pd_low": report(0.003, [1.0, 0.4])})[0]            # no ideal run to compare with
    assert all(math.isnan(v) for v in alone["window_diff_pct"].values())
    assert [r["run"] for r in rows] == ["pd_ff_ideal", "pd_ff_low", "pd_ideal"]   # sorted by name


def test_the_table_has_a_column_per_error_and_the_drives_figures():
    rows = comparison_rows({"pd_ff_ideal": report(0.002), "pd_ff_low": report(0.003, [1.0, 0.4])})
    lines = comparison_table(rows).split("\n")
    assert lines[0] == ("| run | e1 | e3 | e5 | e7 | Δ vs ideal [%] | peak abs e1 | RMS e1 | peak current [A] "
                        "| current tracking RMS [A] | at V_s [s] | energy drawn [J] |")
    assert lines[1] == "|" + "---|" * 12
    assert lines[2] == "| pd_ff_ideal | 0.002 | 0.5 | -0.2 | 0.1 | – | 1 | 0.1 | 90 / 140 | – | – | – |"
    assert lines[3] == ("| pd_ff_low | 0.003 | 0.5 | -0.2 | 0.1 | +50 / +0 / +0 / +0 | 1 | 0.1 | 90 / 140 | 0.1 / 0.2 "
                        "| 1 / 0.4 | 1e+04 / 1.5e+03 |")
    published = comparison_table(rows, published=True).split("\n")
    assert published[0].endswith(" vs published [%] |") and published[1] == "|" + "---|" * 13
    assert published[2].endswith("| – | – | – | – |")


def test_the_summary_sets_table3_and_the_sampled_design_apart(tmp_path, monkeypatch):
    from arm_flex2.studies import drive
    monkeypatch.setattr(drive, "plot_comparison", lambda out_dir, names: None)
    reports = {"table3_pd_ideal": report(0.02), "table3_pd_generous": report(0.0201, [0.0, 0.0]),
               "pd_ff_ideal": report(0.002), "pd_ff_generous": report(0.00201, [0.0, 0.0]),
               "pd_ff_low": report(0.003, [1.0, 0.4])}
    reports["pd_ff_low"]["sim_message"] = "the drive saturated"
    text = SWEEP.summarize(reports, {"pd_ff_low": "exit 3: diverged\nmore", "pd_ff_starved": "exit 4: stopped"},
                           tmp_path)
    lines = text.split("\n")
    assert lines[0] == "# flex2: the electrical drive against the ideal current source"
    t3 = lines.index("## Table 3: published model and gains, zoh at Ts = 1e-4 s")
    sampled = lines.index("## The sampled design a drive can execute: dlqr, Ts = 1 ms, physical model")
    assert lines[t3 + 2] == ("Generous drive: V_s = 1e+09 V, PWM 200000 Hz, bandwidth 50000 Hz; default drive: "
                             "300 V, 20 kHz, 1 kHz. The last column is ours against the published Table 3 (largest "
                             "|relative difference| of e1, e3, e5, e7).")
    rows = comparison_rows(reports)
    assert lines[t3 + 4:t3 + 8] == comparison_table([r for r in rows if r["run"].startswith("table3_")],
                                                    published=True).split("\n")
    assert lines[sampled + 2] == "Supplies: generous 1e+09 V, default 300 V, low 30 V, starved 15 V."
    assert "Generous drive against ideal, Table 3: the largest |Δ| of any window error is 0.5 %." in lines
    assert "Generous drive against ideal, the sampled design: the largest |Δ| of any window error is 0.5 %." in lines
    assert lines[-2:] == ["- **pd_ff_low failed**: the drive saturated", "- **pd_ff_starved failed**: exit 4: stopped"]
    assert "![position errors]" not in text


def test_the_figure_is_the_pd_ff_runs_errors_one_curve_per_drive(tmp_path, monkeypatch):
    from arm_flex2.analysis import Flex2Recording
    from arm_flex2.studies import drive
    t = np.linspace(0.0, 2.0, 201)
    loaded = []

    def load(path):
        loaded.append(path)
        x = np.outer(np.sin(t), np.arange(1.0, 9.0)) * len(loaded)
        return Flex2Recording(t, x, np.zeros_like(x), np.zeros((201, 2)), {}, [], None, False, "", 0)
    monkeypatch.setattr(drive, "load_recording", load)
    assert drive.plot_comparison(tmp_path, []) is None
    path = drive.plot_comparison(tmp_path, ["pd_ff_ideal", "pd_ff_low"])
    assert path == tmp_path / "drive_comparison.png" and path.stat().st_size > 1000
    assert loaded == [tmp_path / "pd_ff_ideal", tmp_path / "pd_ff_low"]
    monkeypatch.setattr(drive, "plot_comparison", lambda out_dir, names: names and tmp_path / "drive_comparison.png")
    text = SWEEP.summarize({"pd_ff_ideal": report(0.002), "pd_ff_low": report(0.003, [1.0, 0.4])}, {}, tmp_path)
    assert text.split("\n")[-2:] == ["![position errors](drive_comparison.png)", ""]


def test_the_figure_shows_e1_and_e3_on_a_symlog_time_axis(tmp_path, monkeypatch):
    from arm_analysis import report_writer
    from arm_flex2.analysis import Flex2Recording
    from arm_flex2.studies import drive
    t = np.linspace(0.0, 2.0, 201)
    x = np.outer(np.sin(t), np.arange(1.0, 9.0))
    monkeypatch.setattr(drive, "load_recording", lambda path: Flex2Recording(
        t, x, np.zeros_like(x), np.zeros((201, 2)), {}, [], None, False, "", 0))
    saved = []
    save = report_writer.save_figure
    monkeypatch.setattr(drive.report_writer, "save_figure", lambda fig, path: saved.append(fig) or save(fig, path))
    drive.plot_comparison(tmp_path, ["pd_ff_ideal"])
    (fig,) = saved
    e1, e3 = fig.axes
    assert tuple(fig.get_size_inches()) == (8.0, 6.0)
    assert (e1.get_ylabel(), e3.get_ylabel(), e3.get_xlabel()) == ("e1 [rad]", "e3 [rad]", "t [s]")
    assert e1.get_title() == "pd_ff: position errors, ideal current source against the electrical drive"
    assert np.array_equal(e1.get_lines()[0].get_ydata(), x[:, 0]) and np.array_equal(e3.get_lines()[0].get_ydata(),
                                                                                      x[:, 2])
    for ax in (e1, e3):
        assert ax.get_xscale() == "symlog" and ax.xaxis.get_transform().linthresh == 0.1
        assert [t.get_text() for t in ax.get_legend().get_texts()] == ["pd_ff_ideal"]
        assert ax.xaxis.get_gridlines()[0].get_visible() and ax.xaxis.get_gridlines()[0].get_alpha() == 0.3
