"""One sweep run on a Dask worker: `arm run` in a process tree of its own, then its folder in the results.

The run is forked from a warm server that has the command line and matplotlib imported
(arm_bringup.run_server); the launcher's DomainLease (a flock per ROS_DOMAIN_ID, shared by every process of a
machine) gives it a domain no other run on that machine holds. It runs in a fresh attempt folder and is moved
to `<results>/<run name>/` when it ends, so that a retry after a worker's death never meets the files of the
attempt that died; the run dies with the server, which dies with the worker's process (PR_SET_PDEATHSIG), and
stops its nodes.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import time
import uuid
from pathlib import Path

from arm_analysis.study import SweepRun
from arm_bringup import run_server
from arm_bringup.sweep.identity import complete_report, set_text
from arm_common.errors import EXIT_INTERRUPTED

ATTEMPTS = ".attempts"


def child_environment() -> dict:
    env = dict(os.environ)
    env.pop("ARM_ROS_DOMAIN_ID", None)   # every run leases its own domain (arm run would take the user's)
    env.pop("ROS_DOMAIN_ID", None)
    env["ARM_SWEEP_PARENT"] = str(os.getpid())   # a run started cold dies with this process
    return env


def failure_reason(log: Path, n: int = 800) -> str:
    """Why `arm run` failed: its `stack:` and `error` lines (what it tells a user), else its last lines."""
    try:
        lines = log.read_text(errors="replace").strip().splitlines()
    except OSError:
        return ""
    start = next((i for i, line in enumerate(lines) if line.startswith(("stack:", "error:", "arm run:"))), None)
    if start is None:
        return "\n".join(lines[-5:])[-n:]
    said = [lines[start]]
    for line in lines[start + 1:start + 4]:   # the lines the launcher quotes (the sim's last words)
        if not line.strip() or line.startswith(("#", "|", "recording and report:", "analysing")):
            break
        said.append(line.strip())
    return " ".join(said)[:n]


def place_attempt(attempt: Path, final: Path, hash_: str) -> Path:
    """Move a finished attempt to its run's folder (an older or incomplete folder of that name goes)."""
    if final.exists():
        if complete_report(final.parent, final.name, hash_) is not None:   # a twin attempt finished first
            return final
        shutil.rmtree(final, ignore_errors=True)
    os.rename(attempt, final)
    return final


def run_argv(run: SweepRun, bag: Path, plots: bool) -> list[str]:
    """`arm run`'s arguments for `run` into `bag`."""
    argv = [run.scenario, "--out", str(bag)]
    for k, v in run.overrides.items():
        argv += ["--set", f"{k}={set_text(k, v)}"]
    return argv if plots else argv + ["--no-plots"]


def wait_for_run(proc, stop) -> tuple[int, bool]:
    """Wait on the run's process itself (its end frees the worker at once), asking for a stop (SIGINT: the
    launcher stops its nodes) once the sweep's stop event is set; (its exit code, whether it was asked)."""
    asked = False
    while True:
        proc.join(timeout=0.5)
        if proc.exitcode is not None:
            return proc.exitcode, asked
        if not asked and stop.is_set():
            asked = True
            os.kill(proc.pid, signal.SIGINT)


def outcome(code: int, interrupted: bool, report: dict | None, log: Path) -> tuple[str, str]:
    """(status, problem) of a run that ended with `code`: complete needs exit 0 and a report."""
    if interrupted:
        return "interrupted", f"interrupted (exit {code})"
    if code != 0:
        return "failed", f"exit {code}: {failure_reason(log)}"
    if report is None:
        return "failed", f"exit 0 but no report.json: {failure_reason(log)}"
    return "complete", ""


def file_attempt(bag: Path, log: Path, report: dict | None, mark: dict) -> None:
    """The run's log, its mark (in report.json too) beside its bag (made if the run made none)."""
    if not bag.exists():
        bag.mkdir()
    shutil.move(str(log), str(bag / "arm_run.log"))
    if report is not None:
        report["sweep_run"] = mark
        (bag / "report.json").write_text(json.dumps(report, indent=2, default=float))
    (bag / "sweep_run.json").write_text(json.dumps(mark, indent=2))


def execute_run(run: SweepRun, results: str, run_hash_: str, version: str, plots: bool, stop_name: str) -> dict:
    """One run on this worker: `arm run` into a fresh attempt folder, then into `<results>/<name>`.

    Returns {name, status (complete | failed | interrupted), exit_code, problem, report, worker, wall_s, ...}.
    The sweep's stop event (a distributed.Event) interrupts it: SIGINT, and the launcher stops its nodes."""
    from distributed import Event, get_worker
    stop = Event(stop_name)
    base = {"name": run.name, "run_hash": run_hash_, "code_version": version, "host": socket.gethostname(),
            "worker": str(get_worker().name)}
    if stop.is_set():
        return {**base, "status": "interrupted", "exit_code": None, "problem": "not started: sweep interrupted",
                "report": None, "wall_s": 0.0}
    attempt_root = Path(results) / ATTEMPTS / f"{run.name}-{uuid.uuid4().hex[:8]}"
    attempt_root.mkdir(parents=True)
    bag, log = attempt_root / run.name, attempt_root / "arm_run.log"
    started = time.time()
    code, asked = wait_for_run(run_server.start(run_argv(run, bag, plots), log, child_environment()), stop)
    ended = time.time()
    report_file = bag / "report.json"
    report = json.loads(report_file.read_text()) if report_file.exists() else None
    status, problem = outcome(code, asked or code == EXIT_INTERRUPTED, report, log)
    mark = {**base, "status": status, "exit_code": code, "problem": problem, "started_at": started,
            "ended_at": ended, "wall_s": ended - started, "attempt": attempt_root.name}
    file_attempt(bag, log, report, mark)
    place_attempt(bag, Path(results) / run.name, run_hash_)
    shutil.rmtree(attempt_root, ignore_errors=True)
    return {**mark, "report": report}
