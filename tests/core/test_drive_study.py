"""The flex2-drive sweep's comparison, from reports shaped as `arm run` writes them."""
import math

import pytest

from arm_analysis.flex2.drive_study import SWEEP, comparison_rows, comparison_table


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
