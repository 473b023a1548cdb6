"""`arm sweep flex1-weights` (arm_flex1.study): one step per current weight R, and their table."""
import pytest


def test_the_weights_sweep_runs_one_step_per_r_and_tabulates_them():
    from arm_flex1.study import R_VALUES, SWEEP
    runs = SWEEP.runs({"duration": 1.0})
    assert [r.overrides["R"] for r in runs] == list(R_VALUES) and {r.scenario for r in runs} == {"flex1-step"}
    with pytest.raises(ValueError, match="do not --set R"):
        SWEEP.runs({"R": 2.0})
    step = {"overshoot_pct": 0.0, "rise_s": 0.2, "settling_s": None, "peak_current_a": 10.0, "rms_current_a": 1.0}
    text = SWEEP.summarize({"R=10": {"step": step, "design": {"R": 10.0}}, "R=1": {"step": step, "design": {"R": 1.0}}},
                           {"R=0.1": "exit 4: stack: the sim stopped"}, None)
    assert text.index("| 1.0 |") < text.index("| 10.0 |") and "not reached" in text and "R=0.1: exit 4" in text


def test_each_run_is_flex1_step_with_its_r_and_the_users_settings():
    from arm_flex1.study import R_VALUES, SWEEP
    assert R_VALUES == (0.1, 1.0, 10.0)
    runs = SWEEP.runs({"setpoint": 0.5})
    assert [r.name for r in runs] == ["R=0.1", "R=1", "R=10"]
    assert [r.overrides for r in runs] == [{"setpoint": 0.5, "R": r} for r in R_VALUES]


def test_the_table_has_a_row_per_run_ordered_by_r_and_the_failures_below():
    from arm_flex1.study import SWEEP
    step = {"overshoot_pct": 3.6789, "rise_s": 0.21234, "settling_s": 0.71234, "peak_current_a": 12.3456,
            "rms_current_a": 1.23456}
    text = SWEEP.summarize({"b": {"step": step, "design": {"R": 10.0}},
                            "a": {"step": {**step, "settling_s": float("nan")}, "design": {}}},
                           {"R=0.1": "exit 4: stack: the sim stopped\nmore", "R=5": ""}, None)
    assert text.split("\n") == [
        "# flex1-weights: the LQR's current weight R on flex1-step", "",
        "| R [1/A²] | overshoot % | rise 10-90 % [s] | settling 2 % [s] | peak current [A] | RMS current [A] |",
        "|---|---|---|---|---|---|",
        "| 10.0 | 3.68 | 0.212 | 0.712 | 12.35 | 1.235 |",
        "| a | 3.68 | 0.212 | not reached | 12.35 | 1.235 |",     # no R in its design: named, and last
        "", "## Failed runs", "",
        "- R=0.1: exit 4: stack: the sim stopped", "- R=5: ", ""]
    assert SWEEP.summarize({}, {}, None).split("\n")[-2] == "|---|---|---|---|---|---|"
