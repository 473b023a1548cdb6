"""What each real-time measure does to the loop at Ts = 1 ms, and the smallest Ts a layout holds. Run:
    eval "$(./arm env)"; python benchmarks/realtime_measures.py [--layout composed] [--seconds 5] [--rounds 2]
    python benchmarks/realtime_measures.py --layout distributed --ts 0.005
    python benchmarks/realtime_measures.py --sweep distributed --ts 0.001 0.002 0.003 0.005 0.008

The measures are the sim's real-time parameters (docs/parameters.md): the clock on its own thread against an
rclpy timer, the garbage collector frozen or off, SCHED_FIFO for the clock thread, a CPU of its own, and the
3D view off. Each configuration is one `arm run flex2-point` of the sampled loop (zoh, dlqr, physical); the
rounds interleave them, so a change of the machine's load touches every configuration. `--sweep LAYOUT`
runs the best configuration at each Ts and says which hold 99 % of the commands in time (on time or late:
within one period) with none lost. Figures only, never pass/fail.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

from arm_devtools.bench import REALTIME_MEASURES, realtime_run

TIMER = {"realtime_thread": "false", "realtime_gc": "normal"}
THREAD = {"realtime_thread": "true", "realtime_gc": "normal"}
# One measure at a time on top of the clock thread, then all of them.
CONFIGURATIONS = {
    "rclpy timer": TIMER,
    "clock thread": THREAD,
    "+ gc frozen": {**THREAD, "realtime_gc": "frozen"},
    "+ gc off": {**THREAD, "realtime_gc": "disabled"},
    "+ SCHED_FIFO 80": {**THREAD, "realtime_priority": 80},
    "+ CPU 1": {**THREAD, "realtime_cpu": 1},
    "+ no 3D view": {**THREAD, "display_hz": 0},
    "all": REALTIME_MEASURES,   # what `arm bench` runs
}
IN_TIME = 0.99


def one_run(out: Path, settings: dict) -> dict:
    """`arm bench`'s real-time run with `settings`, and the share of its commands in time."""
    figures = realtime_run(out, settings)
    if "error" not in figures:
        figures["in_time"] = (figures["on_time"] + figures["late"]) / figures["steps"]
    return figures


def measures(layout: str, seconds: float, rounds: int, Ts: float, tmp: Path) -> dict:
    runs = {name: [] for name in CONFIGURATIONS}
    for i in range(rounds):
        for name, settings in CONFIGURATIONS.items():
            print(f"round {i + 1}/{rounds}: {name}, {layout}...", file=sys.stderr, flush=True)
            runs[name].append(one_run(tmp / f"{layout}_{i}_{len(runs[name])}_{name.strip('+ ')}",
                                      {**settings, "layout": layout, "duration": seconds, "Ts": Ts}))
    return runs


def sweep(layout: str, seconds: float, periods: list[float], tmp: Path) -> dict:
    runs = {}
    for Ts in periods:
        print(f"Ts = {Ts:g} s, {layout}...", file=sys.stderr, flush=True)
        runs[Ts] = one_run(tmp / f"sweep_{Ts:g}", {**CONFIGURATIONS["all"], "layout": layout, "duration": seconds,
                                                   "Ts": Ts})
    held = [Ts for Ts, r in runs.items() if "error" not in r and r["in_time"] >= IN_TIME and r["lost"] == 0]
    return {"runs": runs, "smallest_Ts_held": min(held) if held else None}


def line(name: str, runs: list[dict]) -> str:
    ok = [r for r in runs if "error" not in r]
    if not ok:
        return f"  {name:18s} no report: {runs[0]['error']}"
    med = statistics.median
    return (f"  {name:18s} in time {med(r['in_time'] for r in ok):6.1%}  on time {med(r['on_time'] for r in ok):6.0f}"
            f"  late {med(r['late'] for r in ok):6.0f}  too late {med(r['too_late'] for r in ok):6.0f}"
            f"  lost {med(r['lost'] for r in ok):5.0f}  period {med(r['period_mean_ms'] for r in ok):6.3f} ms"
            f"  jitter p99 {med(r['jitter_p99_ms'] for r in ok):6.3f} ms")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--layout", default="composed", help="the layout whose measures are compared")
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated (= wall) seconds of each run")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--sweep", metavar="LAYOUT", help="instead: the best configuration at each --ts in LAYOUT")
    ap.add_argument("--ts", type=float, nargs="+", default=[0.001, 0.002, 0.003, 0.005, 0.008],
                    help="the periods of --sweep [s]; without it, the first is the period of every run")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        if a.sweep:
            result = sweep(a.sweep, a.seconds, a.ts, Path(tmp))
            if a.json:
                print(json.dumps(result))
                return 0
            print(f"{a.sweep}, configuration 'all', {a.seconds:g} s each:")
            for Ts, r in result["runs"].items():
                print(line(f"Ts = {Ts * 1e3:g} ms", [r]))
            print(f"  smallest Ts with {IN_TIME:.0%} in time and none lost: {result['smallest_Ts_held']}")
            return 0
        result = measures(a.layout, a.seconds, a.rounds, a.ts[0], Path(tmp))
    if a.json:
        print(json.dumps(result))
        return 0
    print(f"{a.layout}, Ts = {a.ts[0] * 1e3:g} ms, {a.seconds:g} s a run, median of {a.rounds} interleaved rounds:")
    for name, runs in result.items():
        print(line(name, runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
