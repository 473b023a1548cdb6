"""`arm bench [--json]`: steps per second of the flex2 point scenario distributed (a process per node) and
composed (one process), and of the numpy-only floor (the same core objects, no middleware), in one
invocation; each node's peak RSS; the analysis time and memory of the distributed run's recording.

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

from arm_common.system import simulate
from arm_common.scenarios import load


def stack_run(out: Path, duration: float, compose: bool, controller: str) -> dict:
    subprocess.run([sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--set", f"duration={duration}",
                    "--set", f"controller={controller}", "--set", f"compose={str(compose).lower()}",
                    "--no-plots", "--out", str(out)], check=True, capture_output=True)
    report = json.loads((out / "report.json").read_text())
    resources = json.loads((out / "run" / "resources.json").read_text())
    return {"steps_per_s": report["steps_per_s"], "steps": report["steps"], "lost": report["counts"],
            "peak_rss_mb": {k: round(v / 1024, 1) for k, v in resources["peak_rss_kb"].items()},
            # CPU per step of each process (startup included): where a step's cost goes.
            "cpu_us_per_step": {k: round(1e6 * v / report["steps"]) for k, v in resources.get("cpu_s", {}).items()}}


def analysis_cost(bag: Path) -> dict:
    """Wall time and peak RSS of `arm analyze` on a recording, in a child process of its own."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "analyze", str(bag), "--json", "--no-plots"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    return {"wall_s": round(time.perf_counter() - t0, 3), "peak_rss_mb": round(usage.ru_maxrss / 1024, 1),
            "exit_code": os.waitstatus_to_exitcode(status)}


def floor(duration: float, controller: str) -> float:
    settings = load("flex2-point").with_overrides({"duration": duration, "controller": controller}).settings
    t0 = time.perf_counter()
    run = simulate("flex2", settings)
    return (len(run.t) - 1) / (time.perf_counter() - t0)


def bench(duration: float, repeat: int, controller: str) -> dict:
    dist, comp, flo = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            dist.append(stack_run(Path(tmp) / f"dist{i}", duration, False, controller))
            comp.append(stack_run(Path(tmp) / f"comp{i}", duration, True, controller))
            flo.append(floor(duration, controller))
        analysis = analysis_cost(Path(tmp) / "dist0")
        same = (json.loads((Path(tmp) / "dist0" / "report.json").read_text())["errors"]
                == json.loads((Path(tmp) / "comp0" / "report.json").read_text())["errors"])
    med = lambda runs: statistics.median(r["steps_per_s"] for r in runs)
    out = {"distributed_steps_per_s": med(dist), "composed_steps_per_s": med(comp),
           "floor_steps_per_s": statistics.median(flo), "duration_s": duration, "controller": controller,
           "repeat": repeat, "distributed_runs": [r["steps_per_s"] for r in dist],
           "composed_runs": [r["steps_per_s"] for r in comp], "floor_runs": flo,
           "peak_rss_mb": {"distributed": dist[0]["peak_rss_mb"], "composed": comp[0]["peak_rss_mb"]},
           "cpu_us_per_step": {"distributed": dist[0]["cpu_us_per_step"], "composed": comp[0]["cpu_us_per_step"]},
           "analysis": analysis, "identical_reports": same}
    out["composed_over_distributed"] = out["composed_steps_per_s"] / out["distributed_steps_per_s"]
    out["floor_over_composed"] = out["floor_steps_per_s"] / out["composed_steps_per_s"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="arm bench", description=__doc__)
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--controller", default="pd_ff")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    r = bench(a.duration, a.repeat, a.controller)
    if a.json:
        print(json.dumps(r))
        return 0
    print(f"flex2-point {a.controller}, {a.duration:g} s, Ts = 1 ms, policy mode, {a.repeat} run(s) each")
    print(f"  distributed (a process per node): {r['distributed_steps_per_s']:8.0f} steps/s")
    print(f"  composed (one process):           {r['composed_steps_per_s']:8.0f} steps/s "
          f"({r['composed_over_distributed']:.2f}x distributed)")
    print(f"  numpy floor (no middleware):      {r['floor_steps_per_s']:8.0f} steps/s "
          f"({r['floor_over_composed']:.2f}x composed)")
    print(f"  identical reports (distributed vs composed): {r['identical_reports']}")
    print(f"  peak RSS [MB] distributed: {r['peak_rss_mb']['distributed']}")
    print(f"  peak RSS [MB] composed:    {r['peak_rss_mb']['composed']}")
    print(f"  CPU per step [µs] distributed: {r['cpu_us_per_step']['distributed']}")
    print(f"  CPU per step [µs] composed:    {r['cpu_us_per_step']['composed']}")
    print(f"  analysis of the distributed recording: {r['analysis']['wall_s']} s, {r['analysis']['peak_rss_mb']} MB")
    return 0
