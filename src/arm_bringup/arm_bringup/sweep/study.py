"""A sweep from start to summary: a study's runs (arm_analysis.study), those not yet complete sent to the
cluster, and one comparison built from their reports alone (summary.md, summary.json).

A study offers `runs(sets) -> list[SweepRun]` and `summarize(reports, failures, out_dir[, sets][, progress])
-> str`. SIGINT or SIGTERM: no new run starts, the running ones are stopped and marked interrupted (never
given to the study), the summary of what finished is written.
"""
from __future__ import annotations

import inspect
import json
import shutil
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from arm_analysis.report_writer import null_non_finite
from arm_analysis.study import SweepRun
from arm_bringup.sweep.driver import (Driver, Submission, SweepInterrupt, check_workers, cluster_client,
                                      dashboard_link, submission_order)
from arm_bringup.sweep.identity import code_version, complete_report, git_commit, run_hash
from arm_bringup.sweep.ledger import Ledger, SweepResult
from arm_bringup.sweep.worker import ATTEMPTS
from arm_common import system


def load_sweep(name: str):
    """The study registered as `name` (a system's `sweeps`); ValueError naming the known ones."""
    sweeps = system.sweeps()
    if name not in sweeps:
        raise ValueError(f"unknown sweep {name!r}; known: {', '.join(sweeps)}")
    return system.load_path(sweeps[name])


def link_runs(out_dir: Path, results: Path, names) -> None:
    """out/<name> -> results/<name>, so that a study that reads recordings beside its summary finds them."""
    for name in names:
        link, target = out_dir / name, results / name
        if target.exists() and not link.exists():
            link.symlink_to(target.resolve(), target_is_directory=True)


@dataclass
class Sweep:
    """One sweep while it runs: its study and runs, where it writes, its code, what became of each run."""
    name: str
    study: object
    runs: list[SweepRun]
    sets: dict
    out_dir: Path
    results: Path
    version: str
    hashes: dict            # run name -> its identity
    ledger: Ledger
    progress: object = print


@dataclass
class Placement:
    """Where the sweep's runs went and how that went."""
    jobs: int | None        # runs at a time (None: as many as the cluster had threads)
    where: str
    wall_s: float = 0.0
    interrupted: bool = False


def open_sweep(name: str, out_dir: Path, sets: dict, progress, results: Path | None) -> Sweep:
    """The study's runs for `sets`, their identities with this code, and the folders (made, absolute: workers
    have other working directories)."""
    study = load_sweep(name)
    runs = study.runs(sets)
    out_dir = Path(out_dir).resolve()
    results = Path(results).resolve() if results else out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    results.mkdir(parents=True, exist_ok=True)
    version = code_version()
    return Sweep(name, study, runs, sets, out_dir, results, version, {r.name: run_hash(r, version) for r in runs},
                 Ledger(len(runs)), progress)


def not_yet_complete(sweep: Sweep) -> list[SweepRun]:
    """The runs to run, costliest first; those complete already in the results (same identity) are skipped."""
    todo = []
    for r in sweep.runs:
        report = complete_report(sweep.results, r.name, sweep.hashes[r.name])
        if report is None:
            todo.append(r)
        else:
            sweep.ledger.skipped(r.name, report)
    if len(todo) < len(sweep.runs):
        sweep.progress(f"{len(sweep.runs) - len(todo)} of {len(sweep.runs)} runs already complete in "
                       f"{sweep.results} (same settings and code {sweep.version}): skipped")
    return submission_order(sweep.study, todo)


def run_on_cluster(sweep: Sweep, todo: list[SweepRun], jobs: int | None, scheduler: str | None,
                   plots: bool) -> Placement:
    """`todo` on the cluster until every run has ended or a signal stopped the sweep."""
    from distributed import Event
    client, cluster, jobs_used, where = cluster_client(scheduler, jobs)
    try:
        if scheduler:
            check_workers(client, sweep.version)
        stop_name = f"arm-sweep-stop-{uuid.uuid4().hex}"
        stop = Event(stop_name, client=client)
        dashboard = dashboard_link(client, embedded=cluster is not None)
        sweep.progress(f"sweep {sweep.name}: {len(todo)} runs, {jobs_used or 'as many as the cluster has threads'} "
                       f"at a time on {where}; results in {sweep.results}"
                       + (f"; dashboard {dashboard}" if dashboard else ""))
        t0 = time.monotonic()
        submission = Submission(str(sweep.results), sweep.hashes, sweep.version, plots, stop_name)
        with SweepInterrupt() as sigint:
            interrupted = Driver(client, submission, jobs_used, sweep.ledger, sweep.progress, sigint, stop).run(todo)
        return Placement(jobs_used, where, time.monotonic() - t0, interrupted)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(name: str, out_dir: Path, jobs: int | None = None, sets: dict | None = None, plots: bool = True,
              progress=print, scheduler: str | None = None, results: Path | None = None) -> SweepResult:
    """Run the study `name` with `sets`: the runs not yet complete in `results` (default `out_dir`) on the
    cluster (`scheduler`, else an embedded one with `jobs` threads), then its summary into `out_dir`."""
    sweep = open_sweep(name, out_dir, dict(sets or {}), progress, results)
    todo = not_yet_complete(sweep)
    placement = Placement(jobs, "nowhere (nothing to run)")
    if todo:
        placement = run_on_cluster(sweep, todo, jobs, scheduler, plots)
        shutil.rmtree(sweep.results / ATTEMPTS, ignore_errors=True)
    for r in sweep.runs:   # never started (an interrupted sweep)
        if r.name not in sweep.ledger.entries:
            sweep.ledger.interrupted(r.name, sweep.hashes[r.name], "not started: sweep interrupted")
    if sweep.results != sweep.out_dir:
        link_runs(sweep.out_dir, sweep.results, sweep.ledger.reports)
    progress(f"writing the summary of {len(sweep.ledger.reports)} reports to {sweep.out_dir / 'summary.md'}...")
    summary = write_summary(sweep, placement)
    return SweepResult(summary, sweep.ledger.failures(), placement.interrupted, sweep.ledger)


def in_study_order(runs: list[SweepRun], reports: dict) -> dict:
    """The reports by the study's order of runs, not the order they finished in (the tables' columns follow it)."""
    return {run.name: reports[run.name] for run in runs if run.name in reports}


def study_text(sweep: Sweep, reports: dict, interrupted: bool) -> str:
    """The study's own summary; after an interrupted sweep, a line instead where its tables need more runs."""
    accepted = inspect.signature(sweep.study.summarize).parameters
    kwargs = {k: v for k, v in (("sets", sweep.sets), ("progress", sweep.progress)) if k in accepted}
    try:
        return sweep.study.summarize(reports, sweep.ledger.failures(), sweep.out_dir, **kwargs)
    except Exception as err:
        if not interrupted:
            raise
        return (f"# {sweep.name}\n\nThe study's tables need more than the runs that finished "
                f"({type(err).__name__}: {err}).")


def counts(ledger: Ledger) -> dict:
    """Runs per outcome, and how many were skipped (complete already)."""
    found = {s: ledger.count(s) for s in ("complete", "failed", "interrupted")}
    found["skipped"] = sum(e.get("skipped", False) for e in ledger.entries.values())
    return found


def account(sweep: Sweep, placement: Placement) -> str:
    """The summary's last lines: the runs' outcomes, where and how long they ran, on which code."""
    outcomes = counts(sweep.ledger)
    text = (f"\n\n{len(sweep.runs)} runs: {outcomes['complete']} complete, {outcomes['failed']} failed, "
            f"{outcomes['interrupted']} interrupted; {outcomes['skipped']} were already done (skipped); "
            f"{placement.jobs or 'as many as the cluster had threads'} at a time on {placement.where}, "
            f"{placement.wall_s:.1f} s wall; code {sweep.version}; "
            f"failed: {', '.join(sweep.ledger.failures()) or 'none'}\n")
    interrupted_runs = sorted(n for n, e in sweep.ledger.entries.items() if e["status"] == "interrupted")
    if interrupted_runs:
        text += f"Interrupted (not in the tables): {', '.join(interrupted_runs)}\n"
    return text


def summary_data(sweep: Sweep, placement: Placement, reports: dict) -> dict:
    """summary.json: the sweep, where it ran, every run's mark and folder, and the reports."""
    runs = {}
    for r in sweep.runs:
        entry = dict(sweep.ledger.entries.get(r.name, {}))
        entry.pop("report", None)
        runs[r.name] = {"scenario": r.scenario, "overrides": r.overrides, **entry, "path": str(sweep.results / r.name)}
    return {"sweep": sweep.name, "code_version": sweep.version, "git_commit": git_commit(), "where": placement.where,
            "jobs": placement.jobs, "wall_s": placement.wall_s, "interrupted": placement.interrupted,
            "counts": counts(sweep.ledger), "sets": sweep.sets, "runs": runs, "reports": reports}


def write_summary(sweep: Sweep, placement: Placement) -> Path:
    """summary.md (the study's text and the account) and summary.json (strict JSON) into the sweep's out_dir."""
    reports = in_study_order(sweep.runs, sweep.ledger.reports)
    summary = sweep.out_dir / "summary.md"
    summary.write_text(study_text(sweep, reports, placement.interrupted) + account(sweep, placement))
    (sweep.out_dir / "summary.json").write_text(json.dumps(null_non_finite(summary_data(sweep, placement, reports)),
                                                           indent=2, allow_nan=False, default=str))
    return summary
