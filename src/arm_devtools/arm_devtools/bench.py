"""`arm bench [--scenario SCENARIO [--set KEY=VALUE ...]] [--json]`: steps per second of a scenario (flex2-point
unless told) in every process layout (distributed: a process per node; composed: one process; containers: sim
and driver, the controllers, the recorder), each beside the middleware's ceiling for the same processes
(`arm_devtools.middleware_floor`: the same topics, QoS, message sizes and executor loop with every computation
taken out), measured in the same invocation, run by run; the numpy-only floor (the scenario's twin: the same core
objects, no middleware, imports apart); each process's peak RSS and CPU per step; the analysis time and memory
of the distributed run's recording; and, per layout, a real-time run of flex2-point's sampled loop at Ts = 1 ms
(`clock=realtime`): its commands on time, late, too late and lost, the mean step period and the tick jitter's
p99, beside the machine's own floor: how late an empty 1 kHz loop with the same measures is woken, alone and
beside a busy Python thread (`arm_devtools.realtime_floor`); `--realtime-seconds 0` leaves them out (another
scenario needs it). How each figure is measured: arm_devtools.bench_runs; the text: arm_devtools.bench_report.

Figures only, never pass/fail: the machine is shared and noisy, so compare the ratios within one run.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

from arm_common.errors import EXIT_BAD_INPUT
from arm_common.scenarios import load, parse_sets
from arm_devtools.bench_report import report_lines
from arm_devtools.bench_runs import (DEFAULT_SCENARIO, LAYOUTS, REALTIME_LAYOUTS, REALTIME_MEASURES, analysis_cost,
                                     ceilings, machine_floor, message_shape, numpy_floor, realtime_run, stack_run)


def say(text: str) -> None:
    """Progress on stderr: stdout stays the report (one JSON object with --json)."""
    print(f"arm bench: {text}", file=sys.stderr, flush=True)


def layout_rounds(tmp: Path, duration: float, repeat: int, controller: str | None, ceiling_seconds: float,
                  target: dict):
    """`repeat` rounds, each a run per layout, the middleware's ceilings and the numpy floor, interleaved so that
    a change of the machine's load touches every figure: (runs, ceiling runs by layout; floor runs). `target`:
    the scenario, its settings and its messages' shape (`bench`)."""
    runs = {layout: [] for layout in LAYOUTS}
    ceiling_runs = {layout: [] for layout in LAYOUTS}
    floors = []
    for i in range(repeat):
        for layout in LAYOUTS:
            say(f"round {i + 1}/{repeat}: a {duration:g} s run, {layout} layout...")
            runs[layout].append(stack_run(tmp / f"{layout}{i}", duration, layout, controller, target["scenario"],
                                          target["sets"]))
        say(f"round {i + 1}/{repeat}: the middleware's ceilings ({ceiling_seconds:g} s each)...")
        for layout, steps_per_s in ceilings(ceiling_seconds, target["shape"]).items():
            ceiling_runs[layout].append(steps_per_s)
        say(f"round {i + 1}/{repeat}: the numpy floor...")
        floors.append(numpy_floor(duration, controller, target["scenario"], target["sets"]))
    return runs, ceiling_runs, floors


def realtime_rounds(tmp: Path, seconds: float) -> tuple[dict, dict]:
    """A real-time run per layout, then the machine's own floor: (runs by layout, the floor)."""
    realtime = {}
    for i, layout in enumerate(REALTIME_LAYOUTS):
        say(f"a {seconds:g} s real-time run at Ts = 1 ms, {layout} layout...")
        realtime[layout] = realtime_run(tmp / f"realtime_{i}", {**REALTIME_MEASURES, "layout": layout,
                                                                "duration": seconds})
    say(f"the machine's real-time floor: an empty 1 kHz loop, {seconds:g} s alone and as long beside a busy "
        "Python thread...")
    return realtime, machine_floor(seconds)


def summary(runs: dict, ceiling_runs: dict, floors: list) -> dict:
    """Each layout's median steps/s against its median ceiling, and the composed run against its bound."""
    med = statistics.median
    layouts = {}
    for layout in LAYOUTS:
        steps_per_s, ceiling = med(r["steps_per_s"] for r in runs[layout]), med(ceiling_runs[layout])
        layouts[layout] = {"steps_per_s": steps_per_s, "ceiling_steps_per_s": ceiling, "ratio": steps_per_s / ceiling,
                           "runs": [r["steps_per_s"] for r in runs[layout]], "ceiling_runs": ceiling_runs[layout],
                           "peak_rss_mb": runs[layout][0]["peak_rss_mb"],
                           "cpu_us_per_step": runs[layout][0]["cpu_us_per_step"]}
    # One process does the middleware's work and the numerics one after the other: its bound adds their times.
    composed, floor = layouts["composed"], med(floors)
    composed["bound_steps_per_s"] = 1 / (1 / composed["ceiling_steps_per_s"] + 1 / floor)
    composed["ratio_to_bound"] = composed["steps_per_s"] / composed["bound_steps_per_s"]
    return {"layouts": layouts, "floor_steps_per_s": floor, "floor_runs": floors,
            # The headline figures at the top level as well, for the scripts that read them there.
            "distributed_steps_per_s": layouts["distributed"]["steps_per_s"],
            "composed_steps_per_s": composed["steps_per_s"],
            "composed_over_distributed": composed["steps_per_s"] / layouts["distributed"]["steps_per_s"],
            "floor_over_composed": floor / composed["steps_per_s"]}


def bench(duration: float, repeat: int, controller: str | None, ceiling_seconds: float,
          realtime_seconds: float = 0.0, scenario: str = DEFAULT_SCENARIO, sets: dict | None = None) -> dict:
    """Every figure of `arm bench` (see the module's docstring) for `scenario` with `sets` (controller None: the
    scenario's own), as one JSON-ready dict."""
    sets = sets or {}
    target = {"scenario": scenario, "sets": sets, "shape": message_shape(scenario, sets, controller),
              "Ts": load(scenario).with_overrides(sets).settings["Ts"]}
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        runs, ceiling_runs, floors = layout_rounds(tmp, duration, repeat, controller, ceiling_seconds, target)
        say("the analysis of the distributed recording...")
        analysis = analysis_cost(tmp / "distributed0")
        realtime, machine = realtime_rounds(tmp, realtime_seconds) if realtime_seconds > 0 else ({}, {})
        errors = [json.loads((tmp / f"{layout}0" / "report.json").read_text())["errors"] for layout in LAYOUTS]
    return {**summary(runs, ceiling_runs, floors), **target, "duration_s": duration, "controller": controller,
            "repeat": repeat, "ceiling_seconds": ceiling_seconds, "analysis": analysis,
            "identical_reports": all(e == errors[0] for e in errors), "realtime": realtime, "realtime_floor": machine}


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="arm bench", description=__doc__)
    ap.add_argument("--scenario", default=DEFAULT_SCENARIO, help="the scenario every layout runs")
    ap.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a setting of the scenario")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--controller", help="default: the scenario's own")
    ap.add_argument("--ceiling-seconds", type=float, default=10.0,
                    help="wall seconds of stepping of each middleware ceiling")
    ap.add_argument("--realtime-seconds", type=float, default=20.0,
                    help="simulated seconds of each layout's real-time run at Ts = 1 ms (0: none)")
    ap.add_argument("--json", action="store_true")
    return ap


def refusal(a: argparse.Namespace) -> str | None:
    """The one line that refuses the arguments, or None: a real-time duration below 0, or above 0 for a
    scenario other than flex2-point's (the real-time runs are its sampled loop)."""
    if a.realtime_seconds < 0:
        return (f"--realtime-seconds = {a.realtime_seconds:g} is invalid: allowed a number in [0, inf) [s] "
                "(0: no real-time runs)")
    if a.realtime_seconds > 0 and a.scenario != DEFAULT_SCENARIO:
        return (f"--realtime-seconds = {a.realtime_seconds:g} is invalid with --scenario {a.scenario}: allowed 0 "
                f"(the real-time runs are {DEFAULT_SCENARIO}'s sampled loop)")
    return None


def main(argv=None) -> int:
    """`arm bench`: the figures as text, or with --json as one JSON object on stdout; 2 for a bad argument,
    scenario or setting (said before any run)."""
    a = parser().parse_args(argv)
    said = refusal(a)
    try:
        sets = parse_sets(a.set or [])
        controller = a.controller or load(a.scenario).with_overrides(sets).settings.get("controller")
        message_shape(a.scenario, sets, controller)   # a bad setting refused now, not after the first run
    except (OSError, ValueError) as err:   # an unknown scenario, a malformed pair, a setting out of its range
        said = said or str(err)
    if said:
        print(f"arm bench: error: {said}", file=sys.stderr)
        return EXIT_BAD_INPUT
    r = bench(a.duration, a.repeat, controller, a.ceiling_seconds, a.realtime_seconds, a.scenario, sets)
    print(json.dumps(r) if a.json else "\n".join(report_lines(r)))
    return 0
