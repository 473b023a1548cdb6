"""`arm bench` (arm_devtools.bench): the rounds interleaved, the medians and ratios, the composed run's bound, the
real-time part only when asked for, and the command line; the measurements themselves are stand-ins here
(test_bench_runs has them)."""
import json

import pytest

from arm_devtools import bench


def stack(steps_per_s):
    return {"steps_per_s": steps_per_s, "peak_rss_mb": {"sim": steps_per_s / 10}, "cpu_us_per_step": {"sim": 7}}


def test_each_layout_is_its_median_against_its_median_ceiling_and_composed_against_its_bound():
    runs = {"distributed": [stack(400.0), stack(300.0), stack(500.0)], "composed": [stack(1000.0), stack(1200.0)],
            "containers": [stack(600.0)]}
    ceilings = {"distributed": [800.0, 900.0, 1000.0], "composed": [2000.0, 4000.0], "containers": [1000.0]}
    s = bench.summary(runs, ceilings, [6000.0, 2000.0, 3000.0])
    d, c = s["layouts"]["distributed"], s["layouts"]["composed"]
    assert (d["steps_per_s"], d["ceiling_steps_per_s"], d["ratio"]) == (400.0, 900.0, 400.0 / 900.0)
    assert d["runs"] == [400.0, 300.0, 500.0] and d["ceiling_runs"] == [800.0, 900.0, 1000.0]
    assert d["peak_rss_mb"] == {"sim": 40.0} and d["cpu_us_per_step"] == {"sim": 7}   # the first round's
    assert (c["steps_per_s"], c["ceiling_steps_per_s"]) == (1100.0, 3000.0)
    assert s["floor_steps_per_s"] == 3000.0 and s["floor_runs"] == [6000.0, 2000.0, 3000.0]
    # one process does a step's middleware work (1/3000 s) and its numerics (1/3000 s) one after the other
    assert c["bound_steps_per_s"] == pytest.approx(1500.0) and c["ratio_to_bound"] == pytest.approx(1100.0 / 1500.0)
    assert (s["distributed_steps_per_s"], s["composed_steps_per_s"]) == (400.0, 1100.0)
    assert s["composed_over_distributed"] == 1100.0 / 400.0 and s["floor_over_composed"] == 3000.0 / 1100.0
    assert s["layouts"]["containers"]["ratio"] == 0.6


class Calls(list):
    """The measurements' calls in order; `targets`: the scenario, settings (and shape) each one was given."""
    targets: list


SHAPE = {"joints": "j1,j2", "motors": "m1", "command": "zoh"}


@pytest.fixture
def measured(monkeypatch):
    """Every measurement a stand-in that notes its call; the runs write the reports the bench compares."""
    calls = Calls()
    calls.targets = []

    def stack_run(out, duration, layout, controller, scenario, sets):
        calls.append(("run", out.name, duration, layout, controller))
        calls.targets.append(("run", scenario, sets))
        out.mkdir()
        (out / "report.json").write_text(json.dumps({"errors": {"e1": 1.0}}))
        return stack({"distributed": 400.0, "composed": 1000.0, "containers": 600.0}[layout])
    monkeypatch.setattr(bench, "stack_run", stack_run)
    monkeypatch.setattr(bench, "ceilings", lambda s, shape: calls.append(("ceilings", s)) or calls.targets.append(
        ("ceilings", shape)) or {"distributed": 800.0, "composed": 2000.0, "containers": 1000.0})
    monkeypatch.setattr(bench, "numpy_floor", lambda d, c, scenario, sets: calls.append(("floor", d, c)) or
                        calls.targets.append(("floor", scenario, sets)) or 5000.0)
    monkeypatch.setattr(bench, "message_shape", lambda scenario, sets, controller: calls.targets.append(
        ("shape", scenario, sets, controller)) or SHAPE)
    monkeypatch.setattr(bench, "analysis_cost", lambda bag: calls.append(("analysis", bag.name)) or {"wall_s": 1.0})
    monkeypatch.setattr(bench, "realtime_run", lambda out, settings: calls.append(
        ("realtime", out.name, settings)) or {"exit_code": 0})
    monkeypatch.setattr(bench, "machine_floor", lambda s: calls.append(("machine", s)) or {"refused": []})
    return calls


def test_the_rounds_interleave_the_runs_the_ceilings_and_the_floor(measured, capsys):
    r = bench.bench(2.0, 2, "pd", 1.5)
    assert measured == [("run", "distributed0", 2.0, "distributed", "pd"), ("run", "composed0", 2.0, "composed", "pd"),
                        ("run", "containers0", 2.0, "containers", "pd"), ("ceilings", 1.5), ("floor", 2.0, "pd"),
                        ("run", "distributed1", 2.0, "distributed", "pd"), ("run", "composed1", 2.0, "composed", "pd"),
                        ("run", "containers1", 2.0, "containers", "pd"), ("ceilings", 1.5), ("floor", 2.0, "pd"),
                        ("analysis", "distributed0")]
    assert (r["duration_s"], r["controller"], r["repeat"], r["ceiling_seconds"]) == (2.0, "pd", 2, 1.5)
    assert (r["analysis"], r["identical_reports"]) == ({"wall_s": 1.0}, True)
    assert (r["realtime"], r["realtime_floor"]) == ({}, {})
    assert r["layouts"]["composed"]["ceiling_runs"] == [2000.0, 2000.0]
    err = capsys.readouterr().err.splitlines()
    assert err[:5] == ["arm bench: round 1/2: a 2 s run, distributed layout...",
                       "arm bench: round 1/2: a 2 s run, composed layout...",
                       "arm bench: round 1/2: a 2 s run, containers layout...",
                       "arm bench: round 1/2: the middleware's ceilings (1.5 s each)...",
                       "arm bench: round 1/2: the numpy floor..."]
    assert err[-1] == "arm bench: the analysis of the distributed recording..."


def test_the_real_time_runs_cover_every_real_time_layout_with_every_measure(measured, capsys):
    r = bench.bench(1.0, 1, "pd_ff", 1.0, realtime_seconds=3.0)
    realtime = [c for c in measured if c[0] == "realtime"]
    assert [c[1] for c in realtime] == ["realtime_0", "realtime_1", "realtime_2", "realtime_3"]
    assert [c[2]["layout"] for c in realtime] == list(bench.REALTIME_LAYOUTS)
    assert all(c[2] == {**bench.REALTIME_MEASURES, "layout": c[2]["layout"], "duration": 3.0} for c in realtime)
    assert measured[-1] == ("machine", 3.0) and r["realtime_floor"] == {"refused": []}
    assert set(r["realtime"]) == set(bench.REALTIME_LAYOUTS)
    err = capsys.readouterr().err
    assert "arm bench: a 3 s real-time run at Ts = 1 ms, composed layout...\n" in err
    assert err.endswith("arm bench: the machine's real-time floor: an empty 1 kHz loop, 3 s alone and as long "
                        "beside a busy Python thread...\n")


def test_reports_that_differ_between_layouts_are_said_so(measured, monkeypatch):
    real = bench.stack_run

    def odd(out, duration, layout, controller, *target):
        result = real(out, duration, layout, controller, *target)
        if layout == "containers":
            (out / "report.json").write_text(json.dumps({"errors": {"e1": 2.0}}))
        return result
    monkeypatch.setattr(bench, "stack_run", odd)
    assert bench.bench(1.0, 1, "pd", 1.0)["identical_reports"] is False


def test_the_command_line_prints_the_text_or_one_json_object(monkeypatch, capsys):
    asked = []
    monkeypatch.setattr(bench, "bench", lambda *a: asked.append(a) or {"fig": 1})
    monkeypatch.setattr(bench, "report_lines", lambda r: [f"text of {r}", "second"])
    assert bench.main([]) == 0
    # flex2-point's own controller, pd_ff
    assert asked == [(20.0, 1, "pd_ff", 10.0, 20.0, "flex2-point", {})]
    assert capsys.readouterr().out == "text of {'fig': 1}\nsecond\n"
    assert bench.main(["--json", "--duration", "2", "--repeat", "3", "--controller", "pd", "--ceiling-seconds", "4",
                       "--realtime-seconds", "0"]) == 0
    assert asked[-1] == (2.0, 3, "pd", 4.0, 0.0, "flex2-point", {}) and capsys.readouterr().out == '{"fig": 1}\n'


def test_a_negative_real_time_duration_is_refused_in_one_line(capsys):
    assert bench.main(["--realtime-seconds", "-1"]) == 2
    assert capsys.readouterr().err == ("arm bench: error: --realtime-seconds = -1 is invalid: allowed a number in "
                                       "[0, inf) [s] (0: no real-time runs)\n")


def test_the_command_line_is_arm_bench():
    assert bench.parser().prog == "arm bench"


def test_the_help_says_each_option_and_its_default(capsys):
    with pytest.raises(SystemExit):
        bench.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    for said in ("--duration DURATION simulated seconds per run", "--ceiling-seconds CEILING_SECONDS wall seconds of "
                 "stepping of each middleware ceiling", "--realtime-seconds REALTIME_SECONDS simulated seconds of "
                 "each layout's real-time run at Ts = 1 ms (0: none)", "--repeat REPEAT", "--controller CONTROLLER "
                 "default: the scenario's own", "--scenario SCENARIO the scenario every layout runs",
                 "--set KEY=VALUE override a setting of the scenario", "--json"):
        assert said in text, said


def test_every_measure_of_a_scenario_gets_its_settings_and_the_ceilings_its_message_shape(measured):
    r = bench.bench(1.0, 1, None, 2.0, scenario="panda-move", sets={"urdf": "panda-elastic"})
    sets = {"urdf": "panda-elastic"}
    assert measured.targets == [("shape", "panda-move", sets, None), ("run", "panda-move", sets),
                                ("run", "panda-move", sets), ("run", "panda-move", sets), ("ceilings", SHAPE),
                                ("floor", "panda-move", sets)]
    assert (r["scenario"], r["sets"], r["shape"], r["Ts"], r["controller"]) == ("panda-move", sets, SHAPE, 0.001,
                                                                                None)


def test_flex2_point_is_the_default_scenario(measured):
    r = bench.bench(1.0, 1, "pd", 2.0)
    assert measured.targets[0] == ("shape", "flex2-point", {}, "pd") and (r["scenario"], r["sets"]) == (
        "flex2-point", {})


def test_the_command_line_runs_a_scenario_with_its_settings_and_its_own_controller(monkeypatch, capsys):
    asked = []
    monkeypatch.setattr(bench, "bench", lambda *a: asked.append(a) or {})
    monkeypatch.setattr(bench, "report_lines", lambda r: [])
    monkeypatch.setattr(bench, "message_shape", lambda *a: asked.append(("shape", *a)))
    assert bench.main(["--scenario", "panda-move", "--set", "urdf=panda-elastic", "--set", "move_time=0.5",
                       "--realtime-seconds", "0"]) == 0
    sets = {"urdf": "panda-elastic", "move_time": 0.5}
    assert asked == [("shape", "panda-move", sets, "lqr"), (20.0, 1, "lqr", 10.0, 0.0, "panda-move", sets)]
    assert bench.main(["--scenario", "panda-move", "--controller", "pd_gravity", "--realtime-seconds", "0"]) == 0
    assert asked[-1] == (20.0, 1, "pd_gravity", 10.0, 0.0, "panda-move", {})


@pytest.mark.parametrize("argv, said", [
    (["--scenario", "panda-move"], "--realtime-seconds = 20 is invalid with --scenario panda-move: allowed 0 (the "
                                   "real-time runs are flex2-point's sampled loop)"),
    (["--scenario", "panda-move", "--realtime-seconds", "0.5"], "--realtime-seconds = 0.5 is invalid with "
     "--scenario panda-move: allowed 0 (the real-time runs are flex2-point's sampled loop)"),
    (["--scenario", "no-such", "--realtime-seconds", "0"], "no scenario 'no-such'; try `arm list`"),
    (["--set", "Ts", "--realtime-seconds", "0"], "--set expects key=value, got 'Ts'"),
    (["--set", "Ts=-1.0", "--realtime-seconds", "0"], "parameter 'Ts' = -1.0 is invalid: allowed a number in "
                                                      "[1e-09, 0.1] [s]"),
])
def test_a_bad_scenario_or_setting_is_refused_in_one_line_before_any_run(argv, said, monkeypatch, capsys):
    monkeypatch.setattr(bench, "bench", lambda *a: pytest.fail("the bench ran"))
    assert bench.main(argv) == 2
    assert capsys.readouterr().err == f"arm bench: error: {said}\n"


def test_half_a_second_of_real_time_is_run_too(measured):
    assert set(bench.bench(1.0, 1, "pd_ff", 1.0, realtime_seconds=0.5)["realtime"]) == set(bench.REALTIME_LAYOUTS)
