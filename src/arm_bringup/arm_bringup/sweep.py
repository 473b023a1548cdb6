"""`arm sweep NAME`: a study's runs on a Dask cluster, resumable, then one comparison built from their reports.

A study (arm_analysis.study) offers `runs(sets) -> list[SweepRun]` and `summarize(reports, failures, out_dir[,
sets][, progress]) -> str`. Every run is submitted to a `distributed` Client: an embedded LocalCluster (threads in
this process over the in-process transport; only its status page listens, on 127.0.0.1) or, with `--scheduler
tcp://HOST:PORT`, an existing cluster whose workers run the same install (checked: their code version).
At most `--jobs` runs are out at a time (default: the cores here, or the cluster's threads).

On its worker a run is `arm run SCENARIO --out ... --set k=v ...` in its own process tree, forked from a warm
server that has the command line and matplotlib imported (arm_bringup.run_server): the launcher's
DomainLease (flock per ROS_DOMAIN_ID, shared by every process of a machine) gives it a domain no other run on
that machine holds. It runs in a fresh attempt folder and is moved to `<results>/<run name>/` when it ends, so
that a retry after a worker's death never meets the files of the attempt that died; the `arm run` process
dies with the server, which dies with the worker's process (PR_SET_PDEATHSIG), and stops its nodes.

A run is identified by a hash of its scenario, its settings after overrides and the code version (the hash of
the project's installed sources and the numerics libraries' versions). A run whose report.json carries the
same hash and a final outcome (exit 0, or 3: diverged, a deterministic result in lockstep) is skipped when the
sweep is started again with the same `--results`. summary.md and summary.json are made from the reports alone.
SIGINT or SIGTERM: no new run starts, the running ones are stopped and marked interrupted (never given to the
study), the summary of what finished is written, and the exit code is 130.
"""
from __future__ import annotations

import hashlib
import inspect
import json
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from arm_analysis.report_writer import null_non_finite
from arm_analysis.study import SweepRun
from arm_bringup import run_server
from arm_common import scenarios, system
from arm_common.errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_NODE_FAILED

# Exit codes of `arm run` that end a run for good: done, and diverged (lockstep makes it deterministic).
FINAL_EXIT_CODES = (0, 3)
PROJECT_PACKAGES = ("arm_common", "arm_models", "arm_sim", "arm_control", "arm_motor_drive", "arm_recording",
                    "arm_analysis", "arm_bringup")
NUMERIC_LIBRARIES = ("numpy", "scipy", "control")
ATTEMPTS = ".attempts"
RETRIES = 2
STOP_GRACE_S = 120.0    # how long an interrupted sweep waits for its runs to stop and be marked


def load_sweep(name: str):
    sweeps = system.sweeps()
    if name not in sweeps:
        raise ValueError(f"unknown sweep {name!r}; known: {', '.join(sweeps)}")
    return system.load_path(sweeps[name])


# -- what identifies a run --------------------------------------------------------------------------------
def _package_files(package: str):
    from importlib.util import find_spec
    spec = find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        return
    root = Path(list(spec.submodule_search_locations)[0]).resolve()
    for f in sorted(root.rglob("*.py")):
        yield f"{package}/{f.relative_to(root)}", f
    seen = set()
    for d in scenarios.package_scenario_dirs(package):
        for f in sorted(d.glob("*.yaml")):
            if f.name not in seen:
                seen.add(f.name)
                yield f"{package}/scenarios/{f.name}", f


def code_version() -> str:
    """The hash of every installed source file of the project (each registered system's package too) and of
    the numerics libraries' versions: equal on every machine that runs the same code."""
    from importlib.metadata import PackageNotFoundError, entry_points, version
    packages = set(PROJECT_PACKAGES) | {ep.value.split(":")[0].split(".")[0]
                                        for ep in entry_points(group=system.ENTRY_POINT_GROUP)}
    h = hashlib.sha256()
    for package in sorted(packages):
        for name, path in _package_files(package):
            h.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    for lib in NUMERIC_LIBRARIES:
        try:
            h.update(f"{lib}=={version(lib)}\0".encode())
        except PackageNotFoundError:
            h.update(f"{lib} absent\0".encode())
    return "src-" + h.hexdigest()[:16]


def git_commit() -> str | None:
    """The checkout's commit, for the record (the code version is the source hash: a tree may be edited)."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10,
                             cwd=Path(__file__).resolve().parent)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None


def set_text(key: str, value) -> str:
    """`--set` text that `arm run` parses back to exactly `value` (a string that YAML reads as something else
    is quoted; anything else that does not come back is refused: the hash would lie)."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = ".inf" if value == math.inf else "-.inf" if value == -math.inf else repr(value)
        if "e" in text and "." not in text.split("e")[0]:   # YAML 1.1 reads 1e-05 as a string
            mantissa, exponent = text.split("e")
            text = f"{mantissa}.0e{exponent}"
    else:
        text = str(value)
        if isinstance(value, str) and scenarios.parse_value(text) != value:   # "3" would arrive as 3
            text = "'" + value.replace("'", "''") + "'"
    parsed = scenarios.parse_value(text)
    if parsed != value or type(parsed) is not type(value):
        raise ValueError(f"setting {key}={value!r} does not survive `--set` (reads back as {parsed!r})")
    return text


def resolved_settings(run: SweepRun) -> tuple[str, dict]:
    """(scenario name, its settings after the run's overrides), as `arm run` will see them."""
    scn = scenarios.load(run.scenario).with_overrides(
        {k: scenarios.parse_value(set_text(k, v)) for k, v in run.overrides.items()})
    return scn.name, scn.settings


def run_hash(run: SweepRun, version: str) -> str:
    scenario, settings = resolved_settings(run)
    text = json.dumps({"scenario": scenario, "settings": settings, "code": version}, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def complete_report(results: Path, name: str, hash_: str) -> dict | None:
    """The report of a finished run of this identity in `results`, or None."""
    try:
        report = json.loads((results / name / "report.json").read_text())
    except (OSError, ValueError):
        return None
    mark = report.get("sweep_run", {})
    if mark.get("run_hash") == hash_ and mark.get("status") in ("complete", "failed") \
            and mark.get("exit_code") in FINAL_EXIT_CODES:
        return report
    return None


# -- on a worker ------------------------------------------------------------------------------------------
def _child_environment() -> dict:
    env = dict(os.environ)
    env.pop("ARM_ROS_DOMAIN_ID", None)   # every run leases its own domain (arm run would take the user's)
    env.pop("ROS_DOMAIN_ID", None)
    env["ARM_SWEEP_PARENT"] = str(os.getpid())   # a run started cold dies with this process
    return env


def _reason(log: Path, n: int = 800) -> str:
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


def _place(attempt: Path, final: Path, hash_: str) -> Path:
    """Move a finished attempt to its run's folder (an older or incomplete folder of that name goes)."""
    if final.exists():
        if complete_report(final.parent, final.name, hash_) is not None:   # a twin attempt finished first
            return final
        shutil.rmtree(final, ignore_errors=True)
    os.rename(attempt, final)
    return final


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
    results_dir = Path(results)
    attempt_root = results_dir / ATTEMPTS / f"{run.name}-{uuid.uuid4().hex[:8]}"
    attempt_root.mkdir(parents=True)
    bag, log = attempt_root / run.name, attempt_root / "arm_run.log"
    argv = ["run", run.scenario, "--out", str(bag)]
    for k, v in run.overrides.items():
        argv += ["--set", f"{k}={set_text(k, v)}"]
    if not plots:
        argv.append("--no-plots")
    started = time.time()
    interrupted = False
    proc = run_server.start(argv, log, _child_environment())
    # Wait on the process itself (its end frees the worker at once), asking for a stop every 0.5 s.
    while True:
        proc.join(timeout=0.5)
        if proc.exitcode is not None:
            code = proc.exitcode
            break
        if not interrupted and stop.is_set():
            interrupted = True
            os.kill(proc.pid, signal.SIGINT)
    ended = time.time()
    interrupted = interrupted or code == EXIT_INTERRUPTED
    report_file = bag / "report.json"
    report = json.loads(report_file.read_text()) if report_file.exists() else None
    if interrupted:
        status, problem = "interrupted", f"interrupted (exit {code})"
    else:
        status = "complete" if code == 0 and report is not None else "failed"
        problem = "" if code == 0 else f"exit {code}: {_reason(log)}"
        if report is None and not problem:
            problem = f"exit 0 but no report.json: {_reason(log)}"
    mark = {**base, "status": status, "exit_code": code, "problem": problem, "started_at": started,
            "ended_at": ended, "wall_s": ended - started, "attempt": attempt_root.name}
    if not bag.exists():
        bag.mkdir()
    shutil.move(str(log), str(bag / "arm_run.log"))
    if report is not None:
        report["sweep_run"] = mark
        report_file.write_text(json.dumps(report, indent=2, default=float))
    (bag / "sweep_run.json").write_text(json.dumps(mark, indent=2))
    _place(bag, results_dir / run.name, run_hash_)
    shutil.rmtree(attempt_root, ignore_errors=True)
    return {**mark, "report": report}


# -- the sweep --------------------------------------------------------------------------------------------
def _fmt_s(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600}h{seconds // 60 % 60:02d}m" if seconds >= 3600 else \
        f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


@dataclass
class Ledger:
    """What became of every run of a sweep."""
    total: int
    entries: dict = field(default_factory=dict)     # name -> the run's mark (status, exit_code, problem...)
    t0: float = field(default_factory=time.monotonic)
    ran: int = 0

    def count(self, status: str) -> int:
        return sum(e["status"] == status for e in self.entries.values())

    def line(self, running: int) -> str:
        done, failed = self.count("complete"), self.count("failed")
        left = self.total - len(self.entries)
        eta = "–"
        if self.ran:
            eta = _fmt_s((time.monotonic() - self.t0) / self.ran * left)
        return f"[{done}/{self.total} done, {failed} failed, {running} running, ETA {eta}]"


@dataclass
class SweepResult:
    summary: Path
    failures: dict
    interrupted: bool
    ledger: Ledger


class _Interrupt:
    """SIGINT or SIGTERM while a sweep runs: the first asks it to stop, a second stops waiting for the runs."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.count = 0
        self.old = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self.old = {s: signal.signal(s, self._handler) for s in self.SIGNALS}
        return self

    def _handler(self, signum, frame):
        self.count += 1

    def __exit__(self, *exc):
        for s, old in self.old.items():
            signal.signal(s, old)


class _TerminateAsInterrupt:
    """SIGTERM outside the runs (starting the cluster, writing the summary) ends the sweep as Ctrl-C does, with
    its line of what was kept, instead of killing it without a word."""

    def __enter__(self):
        self.old = None
        if threading.current_thread() is threading.main_thread():
            self.old = signal.signal(signal.SIGTERM, self._handler)
        return self

    @staticmethod
    def _handler(signum, frame):
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        if self.old is not None:
            signal.signal(signal.SIGTERM, self.old)


def _client(scheduler: str | None, jobs: int | None):
    """(client, cluster or None, jobs, where): the cluster the runs go to."""
    from distributed import Client, LocalCluster
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as err:
            raise ValueError(f"no Dask scheduler at {scheduler}: {err}") from err
        try:
            client.wait_for_workers(1, timeout=60)
        except TimeoutError as err:
            client.close()
            raise ValueError(f"the scheduler at {scheduler} has no worker (waited 60 s)") from err
        return client, None, jobs, f"the cluster at {scheduler}"
    jobs = jobs or max(1, os.cpu_count() or 1)
    # Threads in this process over the in-process transport; the scheduler's HTTP server (the dashboard when
    # bokeh is installed) on 127.0.0.1 alone, at a free port. Each run is a process tree of its own anyway.
    cluster = LocalCluster(n_workers=1, threads_per_worker=jobs, processes=False,
                           dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0")
    return Client(cluster), cluster, jobs, "an embedded Dask cluster (this machine)"


def _dashboard(client, embedded: bool) -> str:
    """The cluster's dashboard address, or "" when it has none (a scheduler without bokeh serves only a page
    that asks for it)."""
    try:
        port = client.scheduler_info().get("services", {}).get("dashboard")
        # A lambda travels by value: the scheduler need not have our packages.
        if not port or not client.run_on_scheduler(
                lambda: __import__("importlib.util").util.find_spec("bokeh") is not None):
            return ""
    except (KeyError, AttributeError, OSError):
        return ""
    return f"http://127.0.0.1:{port}/status" if embedded else client.dashboard_link


def _check_workers(client, version: str) -> None:
    """Every worker must run this code: a run made by other code would carry a hash that lies."""
    theirs = client.run(code_version)
    other = {w: v for w, v in theirs.items() if v != version}
    if other:
        raise ValueError("workers run other code than this sweep (" + ", ".join(f"{w}: {v}" for w, v in other.items())
                         + f"; here {version}): install the same tree on them")


def _links(out_dir: Path, results: Path, names) -> None:
    """out/<name> -> results/<name>, so that a study that reads recordings beside its summary finds them."""
    for name in names:
        link, target = out_dir / name, results / name
        if target.exists() and not link.exists():
            link.symlink_to(target.resolve(), target_is_directory=True)


def run_sweep(name: str, out_dir: Path, jobs: int | None = None, sets: dict | None = None, plots: bool = True,
              progress=print, scheduler: str | None = None, results: Path | None = None) -> SweepResult:
    sweep = load_sweep(name)
    sets = dict(sets or {})
    runs = sweep.runs(sets)
    out_dir = Path(out_dir).resolve()
    results = Path(results).resolve() if results else out_dir   # absolute: workers have other working dirs
    out_dir.mkdir(parents=True, exist_ok=True)
    results.mkdir(parents=True, exist_ok=True)
    version = code_version()
    hashes = {r.name: run_hash(r, version) for r in runs}
    ledger = Ledger(len(runs))
    reports: dict = {}
    todo = []
    for r in runs:
        rep = complete_report(results, r.name, hashes[r.name])
        if rep is None:
            todo.append(r)
        else:
            reports[r.name] = rep
            ledger.entries[r.name] = {**rep["sweep_run"], "skipped": True}
    todo = submission_order(sweep, todo)
    if len(todo) < len(runs):
        progress(f"{len(runs) - len(todo)} of {len(runs)} runs already complete in {results} (same settings and "
                 f"code {version}): skipped")
    interrupted = False
    wall = 0.0
    jobs_used = jobs
    where = "nowhere (nothing to run)"
    if todo:
        from distributed import Event
        client, cluster, jobs_used, where = _client(scheduler, jobs)
        try:
            if scheduler:
                _check_workers(client, version)
            stop_name = f"arm-sweep-stop-{uuid.uuid4().hex}"
            stop = Event(stop_name, client=client)
            dashboard = _dashboard(client, embedded=cluster is not None)
            at_a_time = jobs_used or "as many as the cluster has threads"
            progress(f"sweep {name}: {len(todo)} runs, {at_a_time} at a time on {where}; results in {results}"
                     + (f"; dashboard {dashboard}" if dashboard else ""))
            t0 = time.monotonic()
            with _Interrupt() as sigint:
                interrupted = _drive(client, todo, hashes, version, str(results), plots, jobs_used, stop,
                                     stop_name, ledger, reports, progress, sigint)
            wall = time.monotonic() - t0
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        shutil.rmtree(results / ATTEMPTS, ignore_errors=True)
    for r in runs:   # never started (an interrupted sweep)
        ledger.entries.setdefault(r.name, {"name": r.name, "status": "interrupted", "run_hash": hashes[r.name],
                                           "problem": "not started: sweep interrupted", "exit_code": None})
    failures = {n: e["problem"] for n, e in ledger.entries.items() if e["status"] == "failed"}
    if results != out_dir:
        _links(out_dir, results, reports)
    reports = in_study_order(runs, reports)
    progress(f"writing the summary of {len(reports)} reports to {out_dir / 'summary.md'}...")
    summary = _write_summary(sweep, name, runs, reports, failures, ledger, out_dir, results, sets, version,
                             jobs_used, wall, where, interrupted, progress)
    return SweepResult(summary, failures, interrupted, ledger)


def _drive(client, todo, hashes, version, results, plots, jobs, stop, stop_name, ledger, reports, progress,
           sigint) -> bool:
    """Keep `jobs` runs out until every one has ended; True when a SIGINT stopped the sweep."""
    queue = list(todo)
    pending: dict = {}
    limit, limit_at = jobs or 1, -math.inf

    def submit(run):
        future = client.submit(execute_run, run, results, hashes[run.name], version, plots, stop_name,
                               key=f"arm-run-{run.name}-{uuid.uuid4().hex[:8]}", retries=RETRIES, pure=False)
        pending[future] = run

    interrupted_at = None
    while queue or pending:
        if sigint.count and interrupted_at is None:
            interrupted_at = time.monotonic()
            stop.set()
            queue.clear()
            progress(f"interrupted: stopping {len(pending)} running runs (signal again: do not wait for them)")
        if interrupted_at is not None and (sigint.count > 1 or time.monotonic() - interrupted_at > STOP_GRACE_S):
            client.cancel(list(pending))
            for run in pending.values():
                ledger.entries[run.name] = {"name": run.name, "status": "interrupted", "run_hash": hashes[run.name],
                                            "problem": "interrupted: not waited for", "exit_code": None}
            pending.clear()
            break
        if not jobs and time.monotonic() - limit_at > 5.0:   # the cluster's threads, as workers come and go
            limit, limit_at = max(1, sum(client.nthreads().values())), time.monotonic()
        while queue and len(pending) < limit:
            submit(queue.pop(0))
        finished = [f for f in pending if f.done()]
        if not finished:
            _wait_for_one(pending, 0.2)   # a run's end frees its worker at once (and a signal is seen soon)
            continue
        for future in finished:
            run = pending.pop(future)
            if queue:   # the next one goes out before this one is reported: the line counts it as running
                submit(queue.pop(0))
            try:
                result = future.result()
            except Exception as err:   # the task itself failed RETRIES + 1 times, or its worker kept dying
                result = {"name": run.name, "status": "failed", "run_hash": hashes[run.name], "exit_code": None,
                          "problem": f"{type(err).__name__}: {err}", "report": None, "wall_s": 0.0}
            report = result.pop("report", None)
            ledger.entries[run.name] = result
            if result["status"] != "interrupted":
                ledger.ran += 1
                if report is not None:
                    reports[run.name] = report
            said = {"complete": "ok", "interrupted": "interrupted"}.get(result["status"])
            if said is None:
                said = "diverged (exit 3)" if result.get("exit_code") == 3 else "FAILED"
                said += " " + (result["problem"].splitlines() or [""])[0][:200]
            progress(f"{ledger.line(len(pending))} {run.name}: {said} ({result.get('wall_s', 0):.1f} s"
                     + (f" on {result['host']}, worker {result['worker']}" if result.get("host") else "") + ")")
    return interrupted_at is not None


def submission_order(sweep, runs: list[SweepRun]) -> list[SweepRun]:
    """The costliest runs first (the study's own `cost(run)`, else its order): the sweep then ends on short
    runs, not on one long run with the other workers idle."""
    cost = getattr(sweep, "cost", lambda run: 1.0)
    return sorted(runs, key=lambda run: -cost(run))


def in_study_order(runs: list[SweepRun], reports: dict) -> dict:
    """The reports by the study's order of runs, not the order they finished in (the tables' columns follow it)."""
    return {run.name: reports[run.name] for run in runs if run.name in reports}


def _wait_for_one(futures, timeout_s: float) -> None:
    """Until one of `futures` is done, or `timeout_s`."""
    from distributed import wait
    try:
        wait(list(futures), timeout=timeout_s, return_when="FIRST_COMPLETED")
    except TimeoutError:
        pass


def _write_summary(sweep, name, runs, reports, failures, ledger, out_dir, results, sets, version, jobs, wall,
                   where, interrupted, progress=print) -> Path:
    accepted = inspect.signature(sweep.summarize).parameters
    kwargs = {k: v for k, v in (("sets", sets), ("progress", progress)) if k in accepted}
    try:
        text = sweep.summarize(reports, failures, out_dir, **kwargs)
    except Exception as err:
        if not interrupted:
            raise
        text = f"# {name}\n\nThe study's tables need more than the runs that finished ({type(err).__name__}: {err})."
    counts = {s: ledger.count(s) for s in ("complete", "failed", "interrupted")}
    counts["skipped"] = sum(e.get("skipped", False) for e in ledger.entries.values())
    text += (f"\n\n{len(runs)} runs: {counts['complete']} complete, {counts['failed']} failed, "
             f"{counts['interrupted']} interrupted; {counts['skipped']} were already done (skipped); "
             f"{jobs or 'as many as the cluster had threads'} at a time on {where}, {wall:.1f} s wall; code {version}; "
             f"failed: {', '.join(failures) or 'none'}\n")
    interrupted_runs = sorted(n for n, e in ledger.entries.items() if e["status"] == "interrupted")
    if interrupted_runs:
        text += f"Interrupted (not in the tables): {', '.join(interrupted_runs)}\n"
    summary = out_dir / "summary.md"
    summary.write_text(text)
    runs_json = {}
    for r in runs:
        entry = dict(ledger.entries.get(r.name, {}))
        entry.pop("report", None)
        runs_json[r.name] = {"scenario": r.scenario, "overrides": r.overrides, **entry,
                             "path": str(results / r.name)}
    data = {"sweep": name, "code_version": version, "git_commit": git_commit(), "where": where, "jobs": jobs,
            "wall_s": wall, "interrupted": interrupted, "counts": counts, "sets": sets, "runs": runs_json,
            "reports": reports}
    (out_dir / "summary.json").write_text(json.dumps(null_non_finite(data), indent=2, allow_nan=False, default=str))
    return summary


# -- the command line -------------------------------------------------------------------------------------
def add_arguments(p) -> None:
    p.add_argument("name")
    p.add_argument("--jobs", type=int, help="runs at a time (default: the cores here, or the cluster's threads)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="passed to the study (and to every run)")
    p.add_argument("--out", help="directory for the summary (default bags/<sweep>_<time>)")
    p.add_argument("--results", help="directory for the runs, shared by the workers (default: --out); a sweep "
                                     "started again with the same one skips the runs already complete")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="an existing Dask cluster (default: an "
                                                                   "embedded one on this machine)")
    p.add_argument("--samples", type=int, help="samples of a sampling study (flex2-robustness)")
    p.add_argument("--seed", type=int, help="its random seed")
    p.add_argument("--no-plots", action="store_true")


def _resume_command(args, out: Path, results: Path) -> str:
    parts = ["arm sweep", args.name, "--out", str(out)]
    if results != out:
        parts += ["--results", str(results)]
    for flag in ("jobs", "scheduler", "samples", "seed"):
        if getattr(args, flag) is not None:
            parts += [f"--{flag}", str(getattr(args, flag))]
    for pair in args.set or []:
        parts += ["--set", pair]
    if args.no_plots:
        parts.append("--no-plots")
    return " ".join(parts)


def cmd_sweep(args) -> int:
    from arm_common.paths import bags_dir
    out = results = None
    try:
        sets = scenarios.parse_sets(args.set or [])
        options = {k: getattr(args, k) for k in ("samples", "seed") if getattr(args, k) is not None}
        accepted = getattr(load_sweep(args.name), "options", ())
        refused = sorted(set(options) - set(accepted))
        if refused:
            raise ValueError(f"sweep {args.name!r} takes no --{refused[0]}")
        sets.update(options)
        out = Path(args.out) if args.out else bags_dir() / f"{args.name}_{time.strftime('%Y%m%d-%H%M%S')}"
        results = Path(args.results) if args.results else out
        with _TerminateAsInterrupt():
            result = run_sweep(args.name, out, args.jobs, sets, plots=not args.no_plots,
                               progress=lambda line: print(line, file=sys.stderr, flush=True),
                               scheduler=args.scheduler, results=results)
    except (ValueError, FileNotFoundError) as err:
        print(f"arm sweep: error: {err}", file=sys.stderr)   # one line, as every arm command says it
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:   # before the runs, or while the summary was written (the runs had ended)
        if results is None:
            return EXIT_INTERRUPTED
        print(f"interrupted outside the runs: every finished run is kept in {results}; the same command skips "
              f"them and writes the summary: {_resume_command(args, out, results)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(result.summary.read_text())
    if result.interrupted:
        kept = result.ledger.count("complete") + result.ledger.count("failed")
        print(f"interrupted: kept {kept} of {result.ledger.total} finished runs in {results}, summary in {out}; "
              f"resume with: {_resume_command(args, out, results)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"sweep written to {out}", file=sys.stderr)
    return sweep_exit_code(result.ledger.entries)


def sweep_exit_code(entries: dict) -> int:
    """0 when every run completed or diverged (a diverged run, exit 3, is a result of the study: an unstable
    case), else 4 (a run failed)."""
    failed = [e for e in entries.values() if e["status"] == "failed" and e.get("exit_code") not in FINAL_EXIT_CODES]
    return EXIT_NODE_FAILED if failed else 0   # as `arm run` exits when a node fails

