"""What became of every run of a sweep, the reports the study gets, and the line the sweep prints after each run."""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path


def short_duration(seconds: float) -> str:
    """'42s', '3m07s', '2h05m': an ETA as a person reads it."""
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds // 60 % 60:02d}m"
    if seconds >= 60:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds}s"


def said(result: dict) -> str:
    """How the progress line says a run's outcome: ok, interrupted, diverged or FAILED with its first line."""
    if result["status"] == "complete":
        return "ok"
    if result["status"] == "interrupted":
        return "interrupted"
    word = "diverged (exit 3)" if result.get("exit_code") == 3 else "FAILED"
    return word + " " + (result["problem"].splitlines() or [""])[0][:200]


@dataclass
class Ledger:
    """What became of every run of a sweep (`entries`: name -> the run's mark: status, exit_code, problem...) and
    the reports of those that finished (`reports`, for the study)."""
    total: int
    entries: dict = field(default_factory=dict)
    reports: dict = field(default_factory=dict)
    t0: float = field(default_factory=time.monotonic)
    ran: int = 0        # runs that ended here (not skipped, not interrupted): the ETA's pace

    def count(self, status: str) -> int:
        return sum(e["status"] == status for e in self.entries.values())

    def skipped(self, name: str, report: dict) -> None:
        """A run complete already (a sweep started again): its report as it was, marked skipped."""
        self.reports[name] = report
        self.entries[name] = {**report["sweep_run"], "skipped": True}

    def record(self, name: str, result: dict) -> None:
        """A run's end as its worker returned it (its report inside, taken out here)."""
        report = result.pop("report", None)
        self.entries[name] = result
        if result["status"] != "interrupted":
            self.ran += 1
            if report is not None:
                self.reports[name] = report

    def interrupted(self, name: str, run_hash: str, problem: str) -> None:
        """A run the sweep stopped, or never started."""
        self.entries[name] = {"name": name, "status": "interrupted", "run_hash": run_hash, "problem": problem,
                              "exit_code": None}

    def failures(self) -> dict:
        """name -> problem of every failed run."""
        return {n: e["problem"] for n, e in self.entries.items() if e["status"] == "failed"}

    def line(self, running: int) -> str:
        """'[3/10 done, 1 failed, 2 running, ETA 1m05s]': the ETA from the pace of the runs that ran here."""
        left = self.total - len(self.entries)
        eta = short_duration((time.monotonic() - self.t0) / self.ran * left) if self.ran else "–"
        return (f"[{self.count('complete')}/{self.total} done, {self.count('failed')} failed, {running} running, "
                f"ETA {eta}]")


@dataclass
class SweepResult:
    """What `run_sweep` returns: the summary it wrote, the failures, whether a signal stopped it, its ledger."""
    summary: Path
    failures: dict
    interrupted: bool
    ledger: Ledger
