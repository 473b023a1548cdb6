"""A study's tasks on worker processes, with a progress line every few seconds, and stopped as a whole.

`TaskPool(workers, total, say)` runs `submit(fn, *args)` on a process pool, or at once in this process when
`workers` is 1 (the task's future is then already done). Leaving the `with` block on an exception (Ctrl-C, a
failed task) cancels what is queued and terminates the workers that still run: no orphan keeps a core busy.
"""
from __future__ import annotations

import math
import signal
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait


def leave_signals_to_the_parent() -> None:
    """A pool worker ignores Ctrl-C (the terminal sends it to the whole group): the study's own process decides,
    and stops the workers; no worker prints a traceback. SIGTERM ends a worker at once, whatever handler the
    forked parent had installed."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class TaskProgress:
    """A line every LINE_EVERY_S while the tasks run: how many are done and the time left at that pace."""

    LINE_EVERY_S = 5.0

    def __init__(self, total: int, say, name: str):
        self.total, self.say, self.name, self.done = total, say, name, 0
        self.t0 = self.last = time.monotonic()

    def tick(self, n: int = 1) -> None:
        """`n` more tasks are done: say so when LINE_EVERY_S has passed since the last line."""
        self.done += n
        now = time.monotonic()
        if self.say is not None and now - self.last >= self.LINE_EVERY_S:
            self.last = now
            left = (now - self.t0) / self.done * (self.total - self.done) if self.done else math.nan
            eta = f"{left:.0f} s" if math.isfinite(left) else "–"
            self.say(f"{self.name}: {self.done}/{self.total} tasks done ({now - self.t0:.0f} s, ETA {eta})")

    def wait(self, futures) -> None:
        """Until every future is done, ticking as they finish."""
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=self.LINE_EVERY_S, return_when=FIRST_COMPLETED)
            self.tick(len(finished))


class TaskPool:
    """`workers` processes (none when 1) for `total` tasks; `say(text)` gets the progress lines."""

    TERMINATE_GRACE_S = 2.0

    def __init__(self, workers: int, total: int, say, name: str):
        self.progress = TaskProgress(total, say, name)
        self.pool = (ProcessPoolExecutor(max_workers=workers, initializer=leave_signals_to_the_parent)
                     if workers > 1 else None)

    def submit(self, fn, *args) -> Future:
        """fn(*args) on a worker; in this process (done when this returns) when there is no pool."""
        if self.pool is None:
            done = Future()
            done.set_result(fn(*args))
            self.progress.tick()
            return done
        return self.pool.submit(fn, *args)

    def run_here(self, fn, *args):
        """fn(*args) in this process now, counted as a task."""
        result = fn(*args)
        self.progress.tick()
        return result

    def wait(self, futures) -> None:
        """Until every submitted future is done (those run here already are)."""
        if self.pool is not None:
            self.progress.wait(futures)

    def __enter__(self) -> "TaskPool":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.pool is None:
            return
        stopped = exc_type is not None   # interrupted (or failed): no task queued, none left running
        workers_left = list((getattr(self.pool, "_processes", None) or {}).values()) if stopped else []
        manager = getattr(self.pool, "_executor_manager_thread", None)
        self.pool.shutdown(wait=not stopped, cancel_futures=True)
        for process in workers_left:
            process.terminate()
        for process in workers_left:    # a worker that outlives SIGTERM is killed: none is left behind
            process.join(timeout=self.TERMINATE_GRACE_S)
            if process.is_alive():
                process.kill()
        # The pool's own thread reaps the workers it sees die; until it has, a worker it reaped can still read
        # as alive here (two threads wait for one child), so the pool is left once that thread is done.
        if stopped and manager is not None:
            manager.join(timeout=self.TERMINATE_GRACE_S)
