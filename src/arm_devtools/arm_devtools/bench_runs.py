"""How `arm bench` measures each of its figures, each in a child process of its own: a run of the stack in a
layout (of flex2-point, or of the scenario and settings given), a real-time run of the sampled loop, the
analysis of a recording, the middleware's ceilings for the run's message sizes (arm_devtools.middleware_floor),
the machine's real-time floor (arm_devtools.realtime_floor) and the numpy floor.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from arm_common.errors import ArmError
from arm_common.scenarios import load
from arm_common.system import resolve, simulate

DEFAULT_SCENARIO = "flex2-point"
LAYOUTS = ("distributed", "composed", "containers")
# The middleware_floor variant that places its roles as each layout places the nodes.
CEILING_VARIANT = {"distributed": "full", "composed": "composed", "containers": "containers"}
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


def arm_run(out: Path, settings: dict, scenario: str = DEFAULT_SCENARIO) -> subprocess.CompletedProcess:
    """`arm run SCENARIO` with `settings` into `out`, its output captured."""
    sets = [a for k, v in settings.items() for a in ("--set", f"{k}={v}")]
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", "run", scenario, *sets, "--no-plots",
                           "--out", str(out)], capture_output=True, text=True)


def last_line(proc: subprocess.CompletedProcess) -> str:
    """A run's own one-line reason for its end (its last line on stderr)."""
    said = [line for line in proc.stderr.splitlines() if line.strip()]
    return said[-1] if said else "no output"


def on_top(sets: dict | None, **settings) -> dict:
    """`sets` with `settings` on top, but for those None (the scenario's own value stays)."""
    return {**(sets or {}), **{k: v for k, v in settings.items() if v is not None}}


def stack_run(out: Path, duration: float, layout: str, controller: str | None, scenario: str = DEFAULT_SCENARIO,
              sets: dict | None = None) -> dict:
    """One run of `scenario` with `sets` in `layout`: its steps per second, each process's peak memory and CPU
    per step; ArmError with the run's own reason when it failed."""
    proc = arm_run(out, on_top(sets, duration=duration, controller=controller, layout=layout), scenario)
    if proc.returncode != 0:
        raise ArmError(f"the bench's {layout} run ended {proc.returncode}: {last_line(proc)}",
                       exit_code=proc.returncode)
    report = json.loads((out / "report.json").read_text())
    resources = json.loads((out / "run" / "resources.json").read_text())
    return {"steps_per_s": report["steps_per_s"], "steps": report["steps"], "lost": report["counts"],
            "peak_rss_mb": {k: round(v / 1024, 1) for k, v in resources["peak_rss_kb"].items()},
            # CPU per step of each process (startup included): where a step's cost goes.
            "cpu_us_per_step": {k: round(1e6 * v / report["steps"]) for k, v in resources.get("cpu_s", {}).items()}}


def realtime_figures(timing: dict) -> dict:
    """The bench's real-time figures from a report's `realtime` (arm_analysis.loop_timing): counts, not
    fractions."""
    return {"Ts": timing["Ts"], "steps": timing["steps"], **timing["counts"],
            "period_mean_ms": 1e3 * timing["period_s"]["mean"],
            "jitter_p99_ms": 1e3 * timing["period_deviation_s"]["p99"]}


def realtime_run(out: Path, settings: dict) -> dict:
    """One real-time run of the sampled loop with `settings` on top: the counts of its commands and its tick
    timing, or its exit code and last line where it wrote no report."""
    proc = arm_run(out, {**REALTIME_SETTINGS, **settings})
    try:
        report = json.loads((out / "report.json").read_text())
    except (OSError, ValueError):
        return {"exit_code": proc.returncode, "error": last_line(proc)}
    return {"exit_code": proc.returncode, **realtime_figures(report["realtime"])}


def analysis_cost(bag: Path) -> dict:
    """Wall time and peak RSS of `arm analyze` on a recording, in a child process of its own (Linux keeps the
    largest resident set across exec: the figure is at least `arm bench`'s own, small, before it)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "analyze", str(bag), "--json", "--no-plots"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    return {"wall_s": round(time.perf_counter() - t0, 3), "peak_rss_mb": round(usage.ru_maxrss / 1024, 1),
            "exit_code": os.waitstatus_to_exitcode(status)}


def last_json(argv: list[str]) -> object:
    """The JSON a developer tool prints as its last line, run as `python -m <argv>`."""
    out = subprocess.run([sys.executable, "-m", *argv], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def message_shape(scenario: str, sets: dict, controller: str | None = None) -> dict:
    """What sets the sizes of the messages of a run of `scenario` with `sets` and `controller` (None: its own): the
    joints and motors its driver is given, and its command mode; ParameterError (or UrdfError) for a bad
    setting."""
    scn = load(scenario).with_overrides(on_top(sets, controller=controller))
    driver = next(n.params for n in resolve(scn.system, scn.settings) if n.name == "current_driver")
    return {"joints": driver["joints"], "motors": driver["motors"], "command": driver["command"]}


def ceilings(seconds: float, shape: dict | None = None) -> dict:
    """steps/s of the middleware alone for every layout's processes, its messages of `shape` (`message_shape`;
    None: flex2's), in one middleware_floor call."""
    variants = [CEILING_VARIANT[layout] for layout in LAYOUTS]
    options = [a for key, value in (shape or {}).items() for a in (f"--{key}", value)]
    results = last_json(["arm_devtools.middleware_floor", "--json", "--seconds", str(seconds), "--variants",
                         *variants, *options])
    by_variant = {r["variant"]: r["steps_per_s"] for r in results}
    return {layout: by_variant[CEILING_VARIANT[layout]] for layout in LAYOUTS}


def machine_floor(seconds: float) -> dict:
    """The wake-up lateness of an empty 1 kHz loop with the sim's measures, alone and beside a busy Python
    thread (arm_devtools.realtime_floor): the machine's share of the real-time figures."""
    result = last_json(["arm_devtools.realtime_floor", "--json", "--seconds", str(seconds), "--rounds", "1"])
    return {"refused": result["refused"], **{name: runs[0] for name, runs in result["runs"].items()}}


def numpy_floor(duration: float, controller: str | None, scenario: str = DEFAULT_SCENARIO,
                sets: dict | None = None) -> float:
    """steps/s of the scenario's loop without middleware (the twin: the same core objects), imports and the gain
    design apart (a 10-step run first)."""
    scn = load(scenario)
    settings = scn.with_overrides(on_top(sets, duration=duration, controller=controller)).settings
    simulate(scn.system, {**settings, "duration": 10 * settings["Ts"]})
    t0 = time.perf_counter()
    run = simulate(scn.system, settings)
    return (len(run.t) - 1) / (time.perf_counter() - t0)
