"""`arm bench`'s text (arm_devtools.bench_report): every figure on its line, as a developer reads it."""
from arm_devtools.bench_report import layout_lines, realtime_lines, report_lines, run_name

LAYOUT = {"steps_per_s": 400.4, "ceiling_steps_per_s": 800.0, "ratio": 0.5005, "runs": [390.2, 410.6],
          "ceiling_runs": [790.0, 810.0], "peak_rss_mb": {"sim": 90.5}, "cpu_us_per_step": {"sim": 1200}}
RESULT = {"scenario": "flex2-point", "sets": {}, "shape": {"joints": "link1,link2,motor1,motor2", "motors":
          "motor1,motor2", "command": "policy"}, "Ts": 0.001, "controller": "pd_ff", "duration_s": 20.0,
          "repeat": 2, "ceiling_seconds": 10.0,
          "layouts": {"distributed": LAYOUT,
                      "composed": {**LAYOUT, "bound_steps_per_s": 1234.4, "ratio_to_bound": 0.8766}},
          "floor_steps_per_s": 7000.0, "floor_over_composed": 17.483, "identical_reports": True,
          "analysis": {"wall_s": 0.7, "peak_rss_mb": 150.0},
          "realtime": {"composed": {"Ts": 0.001, "steps": 20000, "on_time": 19000, "late": 900, "too_late": 99,
                                    "lost": 1, "period_mean_ms": 1.00012, "jitter_p99_ms": 0.25, "exit_code": 0},
                       "distributed": {"exit_code": 4, "error": "stack: node 'sim' ended"}},
          "realtime_floor": {"refused": ["SCHED_FIFO 80: not permitted"],
                             "alone": {"ticks": 1000, "late_ms": {"p50": 0.05, "p99": 0.2, "max": 1.5},
                                       "later_than": {"0.25 Ts": 3, "1 Ts": 1}}}}


def test_the_layouts_their_bound_the_floor_and_the_costs():
    assert layout_lines(RESULT) == [
        "  layout        steps/s  ceiling  ratio   runs / ceiling runs",
        "  distributed       400      800   0.50   [390, 411] / [790, 810]",
        "  composed          400      800   0.50   [390, 411] / [790, 810]",
        "  composed against its bound (middleware + numerics a step): 1234 steps/s, ratio 0.88",
        "  numpy floor (no middleware):          7000 steps/s (17.48x composed)",
        "  identical reports (every layout): True",
        "  distributed: peak RSS [MB] {'sim': 90.5}",
        "  distributed: CPU per step [µs] {'sim': 1200}",
        "  composed: peak RSS [MB] {'sim': 90.5}",
        "  composed: CPU per step [µs] {'sim': 1200}",
        "  analysis of the distributed recording: 0.7 s, 150.0 MB"]


def test_the_real_time_runs_and_the_machines_floor():
    assert realtime_lines(RESULT) == [
        "  real time at Ts = 0.001 s, composed: 20000 steps, on time 19000, late 900, too late 99, lost 1; period "
        "mean 1.0001 ms, tick jitter p99 0.2500 ms (exit 0)",
        "  real time, distributed: the run ended 4 without a report: stack: node 'sim' ended",
        "  the machine's floor, an empty 1 kHz loop alone: woken late by p50 0.050, p99 0.200, max 1.500 ms; "
        "3 later than 0.25 Ts, 1 later than 1 Ts (of 1000 ticks)",
        "  the machine refused: SCHED_FIFO 80: not permitted"]
    assert realtime_lines({"realtime": {}, "realtime_floor": {}}) == []


def test_the_report_opens_with_what_was_measured():
    lines = report_lines(RESULT)
    assert lines[0] == ("flex2-point pd_ff, 20 s, Ts = 1 ms, policy mode, 2 run(s) each; ceilings: the middleware "
                        "alone, 10 s each")
    assert lines[1:] == layout_lines(RESULT) + realtime_lines(RESULT)


def test_another_scenario_is_named_with_its_settings_its_step_and_its_mode():
    panda = {**RESULT, "scenario": "panda-move", "sets": {"urdf": "panda-elastic", "move_time": 0.5},
             "controller": "lqr", "Ts": 0.002, "shape": {**RESULT["shape"], "command": "zoh"}, "repeat": 1,
             "duration_s": 2.0, "ceiling_seconds": 5.0}
    assert report_lines(panda)[0] == ("panda-move (urdf=panda-elastic, move_time=0.5) lqr, 2 s, Ts = 2 ms, zoh mode, "
                                      "1 run(s) each; ceilings: the middleware alone, 5 s each")
    assert run_name({"scenario": "rrr-square", "sets": {}, "controller": None}) == "rrr-square its own controller"


def test_a_run_without_a_report_leaves_the_next_runs_lines_in_place():
    runs = {"distributed": RESULT["realtime"]["distributed"], "composed": RESULT["realtime"]["composed"]}
    lines = realtime_lines({"realtime": runs, "realtime_floor": {}})
    assert len(lines) == 2 and lines[1].startswith("  real time at Ts = 0.001 s, composed: 20000 steps")
