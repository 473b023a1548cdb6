"""`arm sweep NAME`: a set of runs in parallel (each `arm run` in its own process tree and ROS_DOMAIN_ID),
then one comparison written from their recordings' reports.

A sweep object offers `runs(sets) -> list[SweepRun]` and `summarize(reports, failures, out_dir) -> str`
(markdown; it writes what else it needs into out_dir). A failed run is reported by name and does not
spoil the others.
"""
from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from arm_analysis.study import SweepRun
from arm_common import system

def load_sweep(name: str):
    sweeps = system.sweeps()
    if name not in sweeps:
        raise ValueError(f"unknown sweep {name!r}; known: {', '.join(sweeps)}")
    return system.load_path(sweeps[name])


def _run_one(run: SweepRun, out_dir: Path, plots: bool) -> tuple[str, dict | None, str]:
    bag = out_dir / run.name
    cmd = [sys.executable, "-m", "arm_bringup.cli", "run", run.scenario, "--out", str(bag)]
    for k, v in run.overrides.items():
        cmd += ["--set", f"{k}={v}"]
    if not plots:
        cmd.append("--no-plots")
    t0 = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    report_file = bag / "report.json"
    report = json.loads(report_file.read_text()) if report_file.exists() else None
    if report is not None:
        report["sweep_wall_s"] = time.monotonic() - t0
        report["exit_code"] = proc.returncode
    problem = "" if proc.returncode == 0 else f"exit {proc.returncode}: {proc.stderr.strip()[-800:]}"
    return run.name, report, problem


def run_sweep(name: str, out_dir: Path, jobs: int | None = None, sets: dict | None = None,
              plots: bool = True, progress=print) -> tuple[Path, dict]:
    sweep = load_sweep(name)
    runs = sweep.runs(sets or {})
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs = jobs or max(1, os.cpu_count() or 1)
    reports, failures = {}, {}
    t0 = time.monotonic()
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        for run_name, report, problem in pool.map(lambda r: _run_one(r, out_dir, plots), runs):
            if report is not None:
                reports[run_name] = report
            if problem:
                failures[run_name] = problem
            progress(f"[{len(reports) + len(set(failures) - set(reports))}/{len(runs)}] {run_name}: "
                     f"{'ok' if not problem else 'FAILED ' + problem.splitlines()[0]}")
    wall = time.monotonic() - t0
    if "sets" in inspect.signature(sweep.summarize).parameters:
        text = sweep.summarize(reports, failures, out_dir, sets=sets or {})
    else:
        text = sweep.summarize(reports, failures, out_dir)
    text += f"\n\n{len(runs)} runs, {jobs} at a time, {wall:.1f} s wall; failed: {', '.join(failures) or 'none'}\n"
    summary = out_dir / "summary.md"
    summary.write_text(text)
    (out_dir / "sweep.json").write_text(json.dumps(
        {"sweep": name, "wall_s": wall, "jobs": jobs, "runs": [r.name for r in runs],
         "failures": failures}, indent=2))
    return summary, failures
