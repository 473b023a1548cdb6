"""`arm bench [--json]`: steps per second of the flex2 point scenario in every process layout (distributed: a
process per node; composed: one process; containers: sim and driver, the controllers, the recorder), each beside
the middleware's ceiling for the same processes (`benchmarks/middleware_floor.py`: the same topics, QoS, message
sizes and executor loop with every computation taken out), measured in the same invocation, run by run; the
numpy-only floor (the same core objects, no middleware, imports apart); each process's peak RSS and CPU per
step; the analysis time and memory of the distributed run's recording; and, per layout, a real-time run of
the sampled loop at Ts = 1 ms (`clock=realtime`): its commands on time, late, too late and lost, the mean step
period and the tick jitter's p99, beside the machine's own floor: how late an empty 1 kHz loop with the same
measures is woken, alone and beside a busy Python thread (`benchmarks/realtime_floor.py`); `--realtime-seconds
0` leaves them out.

Figures only, never pass/fail: the machine is shared and noisy, so compare the ratios within one run.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from arm_common.errors import EXIT_BAD_INPUT, ArmError
from arm_common.scenarios import load
from arm_common.system import simulate

LAYOUTS = ("distributed", "composed", "containers")
# The middleware_floor.py variant that places its roles as each layout places the nodes.
CEILING_VARIANT = {"distributed": "full", "composed": "composed", "containers": "containers"}
# benchmarks/ of the source checkout this package is (symlink-)installed from.
MIDDLEWARE_FLOOR = Path(__file__).resolve().parents[3] / "benchmarks" / "middleware_floor.py"
REALTIME_FLOOR = MIDDLEWARE_FLOOR.with_name("realtime_floor.py")


def arm_run(out: Path, settings: dict) -> subprocess.CompletedProcess:
    """`arm run flex2-point` with `settings` into `out`, its output captured."""
    sets = [a for k, v in settings.items() for a in ("--set", f"{k}={v}")]
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", *sets, "--no-plots",
                           "--out", str(out)], capture_output=True, text=True)


def last_line(proc: subprocess.CompletedProcess) -> str:
    """A run's own one-line reason for its end (its last line on stderr)."""
    said = [line for line in proc.stderr.splitlines() if line.strip()]
    return said[-1] if said else "no output"


def stack_run(out: Path, duration: float, layout: str, controller: str) -> dict:
    proc = arm_run(out, {"duration": duration, "controller": controller, "layout": layout})
    if proc.returncode != 0:   # the run's own one-line reason, not a CalledProcessError
        raise ArmError(f"the bench's {layout} run ended {proc.returncode}: {last_line(proc)}",
                       exit_code=proc.returncode)
    report = json.loads((out / "report.json").read_text())
    resources = json.loads((out / "run" / "resources.json").read_text())
    return {"steps_per_s": report["steps_per_s"], "steps": report["steps"], "lost": report["counts"],
            "peak_rss_mb": {k: round(v / 1024, 1) for k, v in resources["peak_rss_kb"].items()},
            # CPU per step of each process (startup included): where a step's cost goes.
            "cpu_us_per_step": {k: round(1e6 * v / report["steps"]) for k, v in resources.get("cpu_s", {}).items()}}


# The sampled loop the real-time clock runs (the policy mode integrates a continuous law: no tick to hold).
REALTIME_SETTINGS = {"clock": "realtime", "Ts": 0.001, "command": "zoh", "gains": "dlqr", "variant": "physical"}
# Every real-time measure the sim has (benchmarks/realtime_measures.py gives each one's effect): the clock on
# its own thread with SCHED_FIFO and a CPU of its own, no collection during the run, no 3D view.
REALTIME_MEASURES = {"realtime_thread": "true", "realtime_gc": "disabled", "realtime_priority": 80,
                     "realtime_cpu": 1, "display_hz": 0}
# Beside the bench's layouts, the control loop in one process with the recorder apart (its callbacks and
# MCAP writing off the loop's core): the container layout a real-time user would pick.
LOOP_APART = "sim+current_driver+lqr_pid+feedforward+reference"
REALTIME_LAYOUTS = LAYOUTS + (LOOP_APART,)


def realtime_run(out: Path, settings: dict) -> dict:
    """One real-time run of the sampled loop with `settings` on top: the counts of its commands and its tick
    timing, or its exit code and last line where it wrote no report."""
    proc = arm_run(out, {**REALTIME_SETTINGS, **settings})
    try:
        report = json.loads((out / "report.json").read_text())
    except (OSError, ValueError):
        return {"exit_code": proc.returncode, "error": last_line(proc)}
    return {"exit_code": proc.returncode, **realtime_figures(report["realtime"])}


def realtime_figures(timing: dict) -> dict:
    """The bench's real-time figures from a report's `realtime` (arm_analysis.loop_timing): counts, not
    fractions."""
    return {"Ts": timing["Ts"], "steps": timing["steps"], **timing["counts"],
            "period_mean_ms": 1e3 * timing["period_s"]["mean"],
            "jitter_p99_ms": 1e3 * timing["period_deviation_s"]["p99"]}


def analysis_cost(bag: Path) -> dict:
    """Wall time and peak RSS of `arm analyze` on a recording, in a child process of its own."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "analyze", str(bag), "--json", "--no-plots"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    return {"wall_s": round(time.perf_counter() - t0, 3), "peak_rss_mb": round(usage.ru_maxrss / 1024, 1),
            "exit_code": os.waitstatus_to_exitcode(status)}


def ceilings(seconds: float) -> dict:
    """steps/s of the middleware alone for every layout's processes (one middleware_floor.py call)."""
    variants = [CEILING_VARIANT[layout] for layout in LAYOUTS]
    out = subprocess.run([sys.executable, str(MIDDLEWARE_FLOOR), "--json", "--seconds", str(seconds),
                          "--variants", *variants], check=True, capture_output=True, text=True)
    by_variant = {r["variant"]: r["steps_per_s"] for r in json.loads(out.stdout.strip().splitlines()[-1])}
    return {layout: by_variant[CEILING_VARIANT[layout]] for layout in LAYOUTS}


def realtime_floor(seconds: float) -> dict:
    """The wake-up lateness of an empty 1 kHz loop with the sim's measures, alone and beside a busy Python
    thread (realtime_floor.py): the machine's share of the real-time figures."""
    out = subprocess.run([sys.executable, str(REALTIME_FLOOR), "--json", "--seconds", str(seconds), "--rounds", "1"],
                         check=True, capture_output=True, text=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    return {"refused": result["refused"], **{name: runs[0] for name, runs in result["runs"].items()}}


def floor(duration: float, controller: str) -> float:
    settings = load("flex2-point").with_overrides({"duration": duration, "controller": controller}).settings
    simulate("flex2", {**settings, "duration": 10 * settings["Ts"]})   # the imports and the gain design apart
    t0 = time.perf_counter()
    run = simulate("flex2", settings)
    return (len(run.t) - 1) / (time.perf_counter() - t0)


def say(text: str) -> None:
    """Progress on stderr: stdout stays the report (one JSON object with --json)."""
    print(f"arm bench: {text}", file=sys.stderr, flush=True)


def bench(duration: float, repeat: int, controller: str, ceiling_seconds: float,
          realtime_seconds: float = 0.0) -> dict:
    runs = {layout: [] for layout in LAYOUTS}
    ceiling_runs = {layout: [] for layout in LAYOUTS}
    flo = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):   # interleaved, so that a change of the machine's load touches every figure
            for layout in LAYOUTS:
                say(f"round {i + 1}/{repeat}: a {duration:g} s run, {layout} layout...")
                runs[layout].append(stack_run(Path(tmp) / f"{layout}{i}", duration, layout, controller))
            say(f"round {i + 1}/{repeat}: the middleware's ceilings ({ceiling_seconds:g} s each)...")
            for layout, steps_per_s in ceilings(ceiling_seconds).items():
                ceiling_runs[layout].append(steps_per_s)
            say(f"round {i + 1}/{repeat}: the numpy floor...")
            flo.append(floor(duration, controller))
        say("the analysis of the distributed recording...")
        analysis = analysis_cost(Path(tmp) / "distributed0")
        realtime, machine = {}, {}
        if realtime_seconds > 0:
            for i, layout in enumerate(REALTIME_LAYOUTS):
                say(f"a {realtime_seconds:g} s real-time run at Ts = 1 ms, {layout} layout...")
                realtime[layout] = realtime_run(Path(tmp) / f"realtime_{i}",
                                                {**REALTIME_MEASURES, "layout": layout, "duration": realtime_seconds})
            say(f"the machine's real-time floor: an empty 1 kHz loop, {realtime_seconds:g} s alone and as long "
                "beside a busy Python thread...")
            machine = realtime_floor(realtime_seconds)
        errors = [json.loads((Path(tmp) / f"{layout}0" / "report.json").read_text())["errors"] for layout in LAYOUTS]
    med = statistics.median
    floor_steps_per_s = med(flo)
    layouts = {}
    for layout in LAYOUTS:
        steps_per_s = med(r["steps_per_s"] for r in runs[layout])
        ceiling = med(ceiling_runs[layout])
        layouts[layout] = {"steps_per_s": steps_per_s, "ceiling_steps_per_s": ceiling, "ratio": steps_per_s / ceiling,
                           "runs": [r["steps_per_s"] for r in runs[layout]], "ceiling_runs": ceiling_runs[layout],
                           "peak_rss_mb": runs[layout][0]["peak_rss_mb"],
                           "cpu_us_per_step": runs[layout][0]["cpu_us_per_step"]}
    # One process does the middleware's work and the numerics one after the other: its bound adds their times.
    composed = layouts["composed"]
    composed["bound_steps_per_s"] = 1 / (1 / composed["ceiling_steps_per_s"] + 1 / floor_steps_per_s)
    composed["ratio_to_bound"] = composed["steps_per_s"] / composed["bound_steps_per_s"]
    out = {"layouts": layouts, "floor_steps_per_s": floor_steps_per_s, "floor_runs": flo,
           "duration_s": duration, "controller": controller, "repeat": repeat, "ceiling_seconds": ceiling_seconds,
           "analysis": analysis, "identical_reports": all(e == errors[0] for e in errors), "realtime": realtime,
           "realtime_floor": machine}
    # The flat figures of earlier versions, for scripts that read them.
    out.update(distributed_steps_per_s=layouts["distributed"]["steps_per_s"],
               composed_steps_per_s=composed["steps_per_s"],
               composed_over_distributed=composed["steps_per_s"] / layouts["distributed"]["steps_per_s"],
               floor_over_composed=floor_steps_per_s / composed["steps_per_s"])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="arm bench", description=__doc__)
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--controller", default="pd_ff")
    ap.add_argument("--ceiling-seconds", type=float, default=10.0,
                    help="wall seconds of stepping of each middleware ceiling")
    ap.add_argument("--realtime-seconds", type=float, default=20.0,
                    help="simulated seconds of each layout's real-time run at Ts = 1 ms (0: none)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    if a.realtime_seconds < 0:
        print(f"arm bench: error: --realtime-seconds = {a.realtime_seconds:g} is invalid: allowed a number "
              "in [0, inf) [s] (0: no real-time runs)", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not MIDDLEWARE_FLOOR.is_file():
        print(f"arm bench: the middleware's ceiling needs {MIDDLEWARE_FLOOR}, which is not here: run arm bench "
              "from a source checkout's environment (eval \"$(./arm env)\")", file=sys.stderr)
        return EXIT_BAD_INPUT
    r = bench(a.duration, a.repeat, a.controller, a.ceiling_seconds, a.realtime_seconds)
    if a.json:
        print(json.dumps(r))
        return 0
    print(f"flex2-point {a.controller}, {a.duration:g} s, Ts = 1 ms, policy mode, {a.repeat} run(s) each; "
          f"ceilings: the middleware alone, {a.ceiling_seconds:g} s each")
    print(f"  {'layout':12s} {'steps/s':>8s} {'ceiling':>8s} {'ratio':>6s}   runs / ceiling runs")
    for layout, f in r["layouts"].items():
        print(f"  {layout:12s} {f['steps_per_s']:8.0f} {f['ceiling_steps_per_s']:8.0f} {f['ratio']:6.2f}   "
              f"{[round(v) for v in f['runs']]} / {[round(v) for v in f['ceiling_runs']]}")
    c = r["layouts"]["composed"]
    print(f"  composed against its bound (middleware + numerics a step): {c['bound_steps_per_s']:.0f} steps/s, "
          f"ratio {c['ratio_to_bound']:.2f}")
    print(f"  numpy floor (no middleware):      {r['floor_steps_per_s']:8.0f} steps/s "
          f"({r['floor_over_composed']:.2f}x composed)")
    print(f"  identical reports (every layout): {r['identical_reports']}")
    for layout, f in r["layouts"].items():
        print(f"  {layout}: peak RSS [MB] {f['peak_rss_mb']}")
        print(f"  {layout}: CPU per step [µs] {f['cpu_us_per_step']}")
    print(f"  analysis of the distributed recording: {r['analysis']['wall_s']} s, {r['analysis']['peak_rss_mb']} MB")
    for layout, f in r["realtime"].items():
        if "error" in f:
            print(f"  real time, {layout}: the run ended {f['exit_code']} without a report: {f['error']}")
            continue
        print(f"  real time at Ts = {f['Ts']:g} s, {layout}: {f['steps']} steps, on time {f['on_time']}, late "
              f"{f['late']}, too late {f['too_late']}, lost {f['lost']}; period mean {f['period_mean_ms']:.4f} ms, "
              f"tick jitter p99 {f['jitter_p99_ms']:.4f} ms (exit {f['exit_code']})")
    for name, f in r["realtime_floor"].items():
        if name == "refused":
            continue
        counts = ", ".join(f"{n} later than {k}" for k, n in f["later_than"].items())
        print(f"  the machine's floor, an empty 1 kHz loop {name}: woken late by p50 {f['late_ms']['p50']:.3f}, "
              f"p99 {f['late_ms']['p99']:.3f}, max {f['late_ms']['max']:.3f} ms; {counts} (of {f['ticks']} ticks)")
    for sentence in r["realtime_floor"].get("refused", []):
        print(f"  the machine refused: {sentence}")
    return 0
