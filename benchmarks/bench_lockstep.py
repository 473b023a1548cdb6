"""Steps per second of the distributed lockstep loop, beside the numpy-only floor, in one invocation.

    ./arm env > /tmp/env && . /tmp/env && python benchmarks/bench_lockstep.py [--duration 5] [--repeat 3]

Prints figures (never asserts them: the machine is shared and noisy); compare the ratio within one run.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from arm_bringup.offline import run_flex2
from arm_bringup.scenarios import load


def distributed(duration: float, controller: str, command: str, Ts: float) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench"
        subprocess.run([sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--set",
                        f"duration={duration}", "--set", f"controller={controller}", "--set", f"command={command}",
                        "--set", f"Ts={Ts}", "--no-plots", "--out", str(out)], check=True,
                       capture_output=True)
        return json.loads((out / "report.json").read_text())["steps_per_s"]


def floor(duration: float, controller: str, command: str, Ts: float) -> float:
    settings = load("flex2-point").with_overrides(
        {"duration": duration, "controller": controller, "command": command, "Ts": Ts}).settings
    t0 = time.perf_counter()
    run = run_flex2(settings)
    return (len(run.t) - 1) / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--controller", default="pd_ff")
    ap.add_argument("--command", default="policy")
    ap.add_argument("--Ts", type=float, default=1e-3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    dist = [distributed(a.duration, a.controller, a.command, a.Ts) for _ in range(a.repeat)]
    flo = [floor(a.duration, a.controller, a.command, a.Ts) for _ in range(a.repeat)]
    result = {"distributed_steps_per_s": statistics.median(dist), "floor_steps_per_s": statistics.median(flo),
              "distributed_runs": dist, "floor_runs": flo}
    result["floor_over_distributed"] = result["floor_steps_per_s"] / result["distributed_steps_per_s"]
    if a.json:
        print(json.dumps(result))
    else:
        print(f"distributed lockstep ({a.command}, {a.controller}, Ts={a.Ts}): median "
              f"{result['distributed_steps_per_s']:.0f} steps/s  runs {[round(v) for v in dist]}")
        print(f"numpy-only floor (same core objects):        median {result['floor_steps_per_s']:.0f} steps/s  "
              f"runs {[round(v) for v in flo]}")
        print(f"floor / distributed = {result['floor_over_distributed']:.2f}")


if __name__ == "__main__":
    main()
