"""The Dask side of a sweep: the cluster its runs go to, and the loop that keeps `jobs` runs out until every one
has ended (or a signal stops it).

Every run is submitted to a `distributed` Client: an embedded LocalCluster (threads in this process over the
in-process transport; only its status page listens, on 127.0.0.1) or, with `--scheduler tcp://HOST:PORT`, an
existing cluster whose workers run the same install (checked: their code version).
"""
from __future__ import annotations

import math
import os
import signal
import threading
import time
import uuid
from dataclasses import dataclass

from arm_analysis.study import SweepRun
from arm_bringup.sweep.identity import code_version
from arm_bringup.sweep.ledger import Ledger, said
from arm_bringup.sweep.worker import execute_run
from arm_common.terminal import leave_terminal

RETRIES = 2
STOP_GRACE_S = 120.0    # how long an interrupted sweep waits for its runs to stop and be marked


class SweepInterrupt:
    """SIGINT, SIGTERM or SIGHUP while a sweep runs: the first asks it to stop, a second stops waiting for the
    runs."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def __init__(self):
        self.count = 0
        self.old = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self.old = {s: signal.signal(s, self._handler) for s in self.SIGNALS}
        return self

    def _handler(self, signum, frame):
        if signum == signal.SIGHUP:   # its terminal closed: the sweep's last lines must not fail
            leave_terminal()
        self.count += 1

    def __exit__(self, *exc):
        for s, old in self.old.items():
            signal.signal(s, old)


def cluster_client(scheduler: str | None, jobs: int | None):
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


def dashboard_link(client, embedded: bool) -> str:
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


def check_workers(client, version: str) -> None:
    """Every worker must run this code: a run made by other code would carry a hash that lies."""
    theirs = client.run(code_version)
    other = {w: v for w, v in theirs.items() if v != version}
    if other:
        raise ValueError("workers run other code than this sweep (" + ", ".join(f"{w}: {v}" for w, v in other.items())
                         + f"; here {version}): install the same tree on them")


@dataclass(frozen=True)
class Submission:
    """What every run of a sweep goes to its worker with (arm_bringup.sweep.worker.execute_run)."""
    results: str            # the folder of the runs, absolute (workers have other working directories)
    hashes: dict            # run name -> its identity (arm_bringup.sweep.identity.run_hash)
    version: str            # the code version every worker must run
    plots: bool
    stop_name: str          # the name of the sweep's stop event (a distributed.Event)


class Driver:
    """Keeps `jobs` runs out on the cluster until every one has ended, or a signal stops the sweep.

    Parameters
    ----------
    client : distributed.Client
    jobs : int or None
        Runs at a time; None: as many as the cluster has threads, read again every 5 s.
    stop : distributed.Event
        Set on the first signal: each worker's run is interrupted, no new one starts.
    sigint : SweepInterrupt
        The signals seen so far.
    """

    def __init__(self, client, submission: Submission, jobs: int | None, ledger: Ledger, progress, sigint, stop):
        self.client, self.submission, self.jobs = client, submission, jobs
        self.ledger, self.progress, self.sigint, self.stop = ledger, progress, sigint, stop
        self.queue: list[SweepRun] = []
        self.pending: dict = {}
        self.limit, self.limit_at = jobs or 1, -math.inf
        self.interrupted_at: float | None = None

    def run(self, todo: list[SweepRun]) -> bool:
        """Every run of `todo` to its end, in that order; True when a signal stopped the sweep."""
        self.queue = list(todo)
        while self.queue or self.pending:
            self.on_signal()
            if self.gave_up():
                break
            self.refresh_limit()
            while self.queue and len(self.pending) < self.limit:
                self.submit(self.queue.pop(0))
            finished = [f for f in self.pending if f.done()]
            if not finished:
                wait_for_one(self.pending, 0.2)   # a run's end frees its worker at once (a signal is seen soon)
                continue
            for future in finished:
                self.finished(future)
        return self.interrupted_at is not None

    def submit(self, run: SweepRun) -> None:
        s = self.submission
        future = self.client.submit(execute_run, run, s.results, s.hashes[run.name], s.version, s.plots, s.stop_name,
                                    key=f"arm-run-{run.name}-{uuid.uuid4().hex[:8]}", retries=RETRIES, pure=False)
        self.pending[future] = run

    def on_signal(self) -> None:
        """The first signal: the runs out are asked to stop (the stop event), the queue is dropped."""
        if self.sigint.count and self.interrupted_at is None:
            self.interrupted_at = time.monotonic()
            self.stop.set()
            self.queue.clear()
            self.progress(f"interrupted: stopping {len(self.pending)} running runs (signal again: do not wait for "
                          "them)")

    def gave_up(self) -> bool:
        """After a second signal, or STOP_GRACE_S after the first: the runs still out are cancelled and marked
        interrupted, not waited for."""
        if self.interrupted_at is None or (self.sigint.count < 2
                                           and time.monotonic() - self.interrupted_at <= STOP_GRACE_S):
            return False
        self.client.cancel(list(self.pending))
        for run in self.pending.values():
            self.ledger.interrupted(run.name, self.submission.hashes[run.name], "interrupted: not waited for")
        self.pending.clear()
        return True

    def refresh_limit(self) -> None:
        """Without --jobs: as many runs as the cluster has threads, as workers come and go."""
        if not self.jobs and time.monotonic() - self.limit_at > 5.0:
            self.limit, self.limit_at = max(1, sum(self.client.nthreads().values())), time.monotonic()

    def finished(self, future) -> None:
        """A run's end into the ledger and the progress line (the next run goes out first: the line counts it)."""
        run = self.pending.pop(future)
        if self.queue:
            self.submit(self.queue.pop(0))
        try:
            result = future.result()
        except Exception as err:   # the task itself failed RETRIES + 1 times, or its worker kept dying
            result = {"name": run.name, "status": "failed", "run_hash": self.submission.hashes[run.name],
                      "exit_code": None, "problem": task_problem(err), "report": None, "wall_s": 0.0}
        self.ledger.record(run.name, result)
        where = f" on {result['host']}, worker {result['worker']}" if result.get("host") else ""
        self.progress(f"{self.ledger.line(len(self.pending))} {run.name}: {said(result)} "
                      f"({result.get('wall_s', 0):.1f} s{where})")


def task_problem(err: BaseException) -> str:
    """What a task's failure says: a worker that cannot import the stack (started outside the install's
    environment) is told how to start it; anything else is its exception."""
    if isinstance(err, ModuleNotFoundError) and (err.name or "").startswith("arm_"):
        return (f"the worker cannot import {err.name}: start it in the project's environment "
                f"(eval \"$(./arm env)\" in its shell, then dask worker ...)")
    return f"{type(err).__name__}: {err}"


def submission_order(sweep, runs: list[SweepRun]) -> list[SweepRun]:
    """The costliest runs first (the study's own `cost(run)`, else its order): the sweep then ends on short
    runs, not on one long run with the other workers idle."""
    cost = getattr(sweep, "cost", lambda run: 1.0)
    return sorted(runs, key=lambda run: -cost(run))


def wait_for_one(futures, timeout_s: float) -> None:
    """Until one of `futures` is done, or `timeout_s`."""
    from distributed import wait
    try:
        wait(list(futures), timeout=timeout_s, return_when="FIRST_COMPLETED")
    except TimeoutError:
        pass
