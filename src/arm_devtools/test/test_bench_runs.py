"""How `arm bench` measures each figure (arm_devtools.bench_runs): the command each child process runs and how its
output becomes the figure, with stand-ins for the children; the real-time figures from a real loop-timing report;
the numpy floor for real."""
import json
import subprocess
import sys
import types

import numpy as np
import pytest

from arm_analysis.loop_timing import LoopTrace, timing_report
from arm_common.errors import ArmError
from arm_devtools import bench_runs
from arm_devtools.bench_runs import realtime_figures


def test_the_bench_reports_counts_the_mean_period_and_the_tick_jitter_p99():
    Ts = 1e-3
    period = np.full(200, Ts)
    period[0] = np.nan                       # the first tick has no period
    period[1:3] = Ts + 4e-4                  # two late ticks: 1 % of the periods stray by 0.4 ms
    trace = LoopTrace(t=np.arange(200) * Ts, latency_s=np.full(200, 1e-4), tick_late_s=np.zeros(200),
                      period_s=period, held=np.zeros(200, bool))
    status = {"name": "sim", "values": {"rt_on_time": "197", "rt_late": "2", "rt_too_late": "1", "rt_lost": "0"}}
    timing = timing_report(trace, Ts, [status])
    figures = realtime_figures(timing)
    assert {k: figures[k] for k in ("Ts", "steps", "on_time", "late", "too_late", "lost")} == \
        {"Ts": Ts, "steps": 200, "on_time": 197, "late": 2, "too_late": 1, "lost": 0}
    assert figures["period_mean_ms"] == pytest.approx(1e3 * np.nanmean(period))
    assert figures["jitter_p99_ms"] == pytest.approx(1e3 * np.percentile(np.abs(period[1:] - Ts), 99))
    assert 0.0 < figures["jitter_p99_ms"] <= 0.4 + 1e-9


def test_the_real_time_runs_take_every_measure_of_the_sim_at_1_ms():
    assert bench_runs.REALTIME_SETTINGS == {"clock": "realtime", "Ts": 0.001, "command": "zoh", "gains": "dlqr",
                                            "variant": "physical"}
    assert bench_runs.REALTIME_MEASURES == {"realtime_thread": "true", "realtime_gc": "disabled",
                                            "realtime_priority": 80, "realtime_cpu": 1, "display_hz": 0}
    assert bench_runs.REALTIME_LAYOUTS == ("distributed", "composed", "containers",
                                           "sim+current_driver+lqr_pid+feedforward+reference")
    assert bench_runs.CEILING_VARIANT == {"distributed": "full", "composed": "composed", "containers": "containers"}


@pytest.fixture
def children(monkeypatch):
    """subprocess.run replaced: each call is noted and answered by `answer(argv)`."""
    calls = []

    def use(answer):
        def run(argv, **options):
            calls.append((argv, options))
            return answer(argv)
        monkeypatch.setattr(bench_runs.subprocess, "run", run)
        return calls
    return use


def done(stdout="", stderr="", code=0):
    return subprocess.CompletedProcess([], code, stdout=stdout, stderr=stderr)


def test_a_run_is_arm_run_of_flex2_point_with_the_settings_and_no_plots(children, tmp_path):
    calls = children(lambda argv: done())
    bench_runs.arm_run(tmp_path / "r", {"duration": 2.0, "layout": "composed"})
    (argv, options), = calls
    assert argv == [sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--set", "duration=2.0", "--set",
                    "layout=composed", "--no-plots", "--out", str(tmp_path / "r")]
    assert options == {"capture_output": True, "text": True}


def test_a_runs_last_word_is_its_last_line_on_stderr():
    assert bench_runs.last_line(done(stderr="running\nstack: sim diverged\n\n  \n")) == "stack: sim diverged"
    assert bench_runs.last_line(done(stderr="")) == "no output"


def test_a_stack_run_gives_its_rate_memory_and_cpu_per_step(children, tmp_path):
    def answer(argv):
        out = tmp_path / "r"
        (out / "run").mkdir(parents=True)
        (out / "report.json").write_text(json.dumps({"steps_per_s": 500.0, "steps": 2000, "counts": {"lost": 0}}))
        (out / "run" / "resources.json").write_text(json.dumps({"peak_rss_kb": {"sim": 102400, "recorder": 51300},
                                                                "cpu_s": {"sim": 3.0, "recorder": 0.5}}))
        return done()
    calls = children(answer)
    assert bench_runs.stack_run(tmp_path / "r", 2.0, "containers", "pd") == {
        "steps_per_s": 500.0, "steps": 2000, "lost": {"lost": 0}, "peak_rss_mb": {"sim": 100.0, "recorder": 50.1},
        "cpu_us_per_step": {"sim": 1500, "recorder": 250}}
    assert calls[0][0][5:11] == ["--set", "duration=2.0", "--set", "controller=pd", "--set", "layout=containers"]


def test_a_stack_run_that_failed_says_why_with_its_code(children, tmp_path):
    children(lambda argv: done(stderr="stack: node 'sim' ended\n", code=4))
    with pytest.raises(ArmError) as failed:
        bench_runs.stack_run(tmp_path / "r", 2.0, "composed", "pd")
    assert str(failed.value) == "the bench's composed run ended 4: stack: node 'sim' ended"
    assert failed.value.exit_code == 4


def test_a_real_time_run_reports_its_figures_or_why_it_has_none(children, tmp_path):
    timing = {"Ts": 0.001, "steps": 10, "counts": {"on_time": 9, "late": 1, "too_late": 0, "lost": 0},
              "period_s": {"mean": 0.001}, "period_deviation_s": {"p99": 0.0002}}

    def answer(argv):
        (tmp_path / "r").mkdir()
        (tmp_path / "r" / "report.json").write_text(json.dumps({"realtime": timing}))
        return done(code=3)
    calls = children(answer)
    assert bench_runs.realtime_run(tmp_path / "r", {"layout": "composed", "Ts": 0.002}) == {
        "exit_code": 3, "Ts": 0.001, "steps": 10, "on_time": 9, "late": 1, "too_late": 0, "lost": 0,
        "period_mean_ms": 1.0, "jitter_p99_ms": 0.2}
    sets = calls[0][0][5:-3]
    assert sets[sets.index("--set") + 1] == "clock=realtime" and "Ts=0.002" in sets and "Ts=0.001" not in sets
    children(lambda argv: done(stderr="error: no\n", code=2))
    assert bench_runs.realtime_run(tmp_path / "none", {}) == {"exit_code": 2, "error": "error: no"}
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "report.json").write_text("{")
    assert bench_runs.realtime_run(tmp_path / "bad", {})["error"] == "error: no"


def test_the_analysis_cost_is_a_real_childs_wall_time_memory_and_code(tmp_path, monkeypatch):
    started = []
    real = subprocess.Popen

    def popen(argv, **options):
        started.append((argv, options))
        return real([sys.executable, "-c", "import sys; x = bytearray(30_000_000); sys.exit(3)"])
    monkeypatch.setattr(bench_runs.subprocess, "Popen", popen)
    cost = bench_runs.analysis_cost(tmp_path / "bag")
    assert started[0] == ([sys.executable, "-m", "arm_bringup.cli", "analyze", str(tmp_path / "bag"), "--json",
                           "--no-plots"], {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL})
    # Linux keeps a process's largest resident set across its exec, so the figure is at least the launching
    # process's own (this test's pytest, hundreds of MB late in the suite) or the child's 30 MB.
    assert cost["exit_code"] == 3 and cost["peak_rss_mb"] > 29.0 and 0.0 < cost["wall_s"] < 60.0
    assert cost["wall_s"] == round(cost["wall_s"], 3) and cost["peak_rss_mb"] == round(cost["peak_rss_mb"], 1)


def test_a_tools_figures_are_its_last_printed_line(children):
    calls = children(lambda argv: done(stdout='progress\n[1, 2]\n'))
    assert bench_runs.last_json(["arm_devtools.x", "--json"]) == [1, 2]
    assert calls == [([sys.executable, "-m", "arm_devtools.x", "--json"], {"check": True, "capture_output": True,
                                                                           "text": True})]


def test_the_ceilings_are_one_middleware_floor_call_for_every_layout(children):
    rows = [{"variant": "full", "steps_per_s": 800.0}, {"variant": "composed", "steps_per_s": 3000.0},
            {"variant": "containers", "steps_per_s": 1500.0}]
    calls = children(lambda argv: done(stdout=json.dumps(rows) + "\n"))
    assert bench_runs.ceilings(2.5) == {"distributed": 800.0, "composed": 3000.0, "containers": 1500.0}
    assert calls[0][0][2:] == ["arm_devtools.middleware_floor", "--json", "--seconds", "2.5", "--variants", "full",
                               "composed", "containers"]


def test_the_machine_floor_is_one_round_of_the_realtime_floor(children):
    result = {"refused": ["SCHED_FIFO: not permitted"], "runs": {"alone": [{"ticks": 5}], "beside Python": [{"t": 6}]}}
    calls = children(lambda argv: done(stdout=json.dumps(result)))
    assert bench_runs.machine_floor(3.0) == {"refused": ["SCHED_FIFO: not permitted"], "alone": {"ticks": 5},
                                             "beside Python": {"t": 6}}
    assert calls[0][0][2:] == ["arm_devtools.realtime_floor", "--json", "--seconds", "3.0", "--rounds", "1"]


def test_the_numpy_floor_runs_the_twin_of_the_scenario(monkeypatch):
    simulated = []

    def simulate(name, settings):
        simulated.append((name, settings["duration"], settings["controller"]))
        return types.SimpleNamespace(t=np.arange(int(round(settings["duration"] / settings["Ts"])) + 1))
    monkeypatch.setattr(bench_runs, "simulate", simulate)
    clock = iter([10.0, 12.5])                   # the run alone is timed: 500 steps in 2.5 s
    monkeypatch.setattr(bench_runs.time, "perf_counter", lambda: next(clock))
    rate = bench_runs.numpy_floor(0.5, "pd")
    assert simulated == [("flex2", 0.01, "pd"), ("flex2", 0.5, "pd")]   # a warm-up of 10 steps, then the run
    assert rate == 200.0


def test_the_numpy_floor_for_real():
    assert bench_runs.numpy_floor(0.02, "pd_ff") > 10.0


def test_a_run_of_another_scenario_is_arm_run_of_it(children, tmp_path):
    calls = children(lambda argv: done())
    bench_runs.arm_run(tmp_path / "r", {"urdf": "panda-elastic"}, "panda-move")
    assert calls[0][0][3:7] == ["run", "panda-move", "--set", "urdf=panda-elastic"]


def test_a_stack_run_puts_the_bench_settings_over_the_scenarios_and_leaves_a_none_controller_out(children,
                                                                                                tmp_path):
    calls = children(lambda argv: done(code=2))
    with pytest.raises(ArmError):
        bench_runs.stack_run(tmp_path / "r", 2.0, "composed", None, "panda-move",
                             {"urdf": "panda-elastic", "layout": "distributed"})
    assert calls[0][0][4:11] == ["panda-move", "--set", "urdf=panda-elastic", "--set", "layout=composed", "--set",
                                 "duration=2.0"]
    assert not any(a.startswith("controller=") for a in calls[0][0])


def test_settings_on_top_of_the_given_ones_but_for_those_none():
    assert bench_runs.on_top({"a": 1, "b": 2}, b=3, c=None, d=4) == {"a": 1, "b": 3, "d": 4}
    assert bench_runs.on_top(None, c=None) == {}
    assert bench_runs.on_top({"c": 5}, c=None) == {"c": 5}


def test_the_message_shape_is_what_the_scenarios_driver_is_given():
    from arm_flex2.model import JOINT_NAMES, MOTOR_NAMES
    assert bench_runs.message_shape("flex2-point", {}) == {"joints": ",".join(JOINT_NAMES),
                                                           "motors": ",".join(MOTOR_NAMES), "command": "policy"}
    assert bench_runs.message_shape("flex2-point", {"command": "zoh"}, "pd")["command"] == "zoh"


def test_the_pandas_messages_carry_its_7_joints_and_with_series_elastic_joints_their_7_rotors_too():
    pytest.importorskip("pinocchio")
    from arm_urdf import panda
    try:
        panda.share_folder()
    except FileNotFoundError as absent:   # the example-robot-data wheel is not installed
        pytest.skip(str(absent))
    links = [f"panda_joint{i}" for i in range(1, 8)]
    rigid = bench_runs.message_shape("panda-move", {})
    elastic = bench_runs.message_shape("panda-move", {"urdf": "panda-elastic"})
    assert rigid["joints"].split(",") == links and elastic["joints"].split(",")[:7] == links
    assert len(elastic["joints"].split(",")) == 14
    assert len(rigid["motors"].split(",")) == len(elastic["motors"].split(",")) == 7
    assert rigid["command"] == elastic["command"] == "zoh"


def test_a_setting_out_of_its_range_is_refused_by_the_shape():
    with pytest.raises(ValueError, match="Ts"):
        bench_runs.message_shape("flex2-point", {"Ts": -1.0})


def test_the_ceilings_take_the_runs_message_shape(children):
    rows = [{"variant": v, "steps_per_s": 1.0} for v in ("full", "composed", "containers")]
    calls = children(lambda argv: done(stdout=json.dumps(rows) + "\n"))
    bench_runs.ceilings(1.0, {"joints": "a,b", "motors": "u", "command": "zoh"})
    assert calls[0][0][-6:] == ["--joints", "a,b", "--motors", "u", "--command", "zoh"]


def test_the_numpy_floor_of_another_scenario_runs_its_system_with_the_settings(monkeypatch):
    simulated = []

    def simulate(name, settings):
        simulated.append((name, settings["duration"], settings["urdf"], settings["controller"]))
        return types.SimpleNamespace(t=np.arange(3))
    monkeypatch.setattr(bench_runs, "simulate", simulate)
    bench_runs.numpy_floor(0.5, None, "panda-move", {"urdf": "panda-elastic", "duration": 9.0})
    assert simulated == [("urdf", 0.01, "panda-elastic", "lqr"), ("urdf", 0.5, "panda-elastic", "lqr")]
