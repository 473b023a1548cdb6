"""A study's tasks on worker processes (arm_flex2.studies.task_pool): results, progress lines, and a stop that
leaves no worker running."""
import os
import signal
import time

import pytest

from arm_flex2.studies import task_pool
from arm_flex2.studies.task_pool import TaskPool, TaskProgress


def ends_within(pid: int, seconds: float) -> bool:
    """Whether process `pid` has ended (gone, or dead and not yet reaped) within `seconds`: read from /proc, not
    from multiprocessing's bookkeeping, which two threads waiting for one child can leave stale."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
        except FileNotFoundError:
            return True
        if state == "Z":
            return True
        time.sleep(0.02)
    return False


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


@pytest.fixture
def clock(monkeypatch):
    c = Clock()
    monkeypatch.setattr(task_pool.time, "monotonic", c)
    return c


def test_progress_says_how_many_are_done_and_the_time_left_at_that_pace(clock):
    said = []
    progress = TaskProgress(4, said.append, "a study")
    clock.now += 2.0
    progress.tick()                                  # 2 s since the last line: not yet
    assert said == [] and progress.done == 1
    clock.now += 4.0
    progress.tick(2)                                 # 6 s: a line; 3 done in 6 s, 1 left: 2 s
    assert said == ["a study: 3/4 tasks done (6 s, ETA 2 s)"]
    clock.now += 4.9
    progress.tick(0)
    assert len(said) == 1                            # 4.9 s since the last line
    clock.now += 0.1
    progress.tick(0)
    assert said[-1] == "a study: 3/4 tasks done (11 s, ETA 4 s)"
    assert TaskProgress.LINE_EVERY_S == 5.0


def test_progress_before_any_task_is_done_has_no_eta_and_without_a_listener_says_nothing(clock):
    said = []
    progress = TaskProgress(2, said.append, "x")
    clock.now += 5.0
    progress.tick(0)
    assert said == ["x: 0/2 tasks done (5 s, ETA –)"]
    quiet = TaskProgress(2, None, "x")
    clock.now += 50.0
    quiet.tick()
    assert quiet.done == 1


def test_one_worker_runs_each_task_here_at_once(monkeypatch):
    monkeypatch.setattr(TaskProgress, "LINE_EVERY_S", 0.0)
    said = []
    with TaskPool(1, 3, said.append, "here") as pool:
        assert pool.pool is None
        first = pool.submit(pow, 2, 10)
        assert first.done() and first.result() == 1024
        assert pool.run_here(os.getpid) == os.getpid()
        last = pool.submit(divmod, 7, 2)
        pool.wait([first, last])
    assert last.result() == (3, 1)
    assert [line.split(" (")[0] for line in said] == ["here: 1/3 tasks done", "here: 2/3 tasks done",
                                                      "here: 3/3 tasks done"]


def test_two_workers_run_the_tasks_in_other_processes(monkeypatch):
    monkeypatch.setattr(TaskProgress, "LINE_EVERY_S", 0.0)
    said = []
    with TaskPool(2, 2, said.append, "there") as pool:
        futures = [pool.submit(os.getpid), pool.submit(signal.getsignal, signal.SIGINT)]
        pool.wait(futures)
    assert futures[0].result() != os.getpid()
    assert futures[1].result() == signal.SIG_IGN          # a worker leaves Ctrl-C to the study's process
    assert said[-1].startswith("there: 2/2 tasks done")
    assert pool.progress.done == 2


def test_a_failure_in_the_study_terminates_the_workers():
    start = time.monotonic()
    with pytest.raises(RuntimeError, match="stop"):
        with TaskPool(2, 10, None, "stopped") as pool:
            running = [pool.submit(time.sleep, 8) for _ in range(3)]   # two running, one handed to the workers
            queued = pool.submit(time.sleep, 8)
            time.sleep(1.0)
            workers = list(pool.pool._processes.values())
            raise RuntimeError("stop")
    for process in workers:                  # terminated, not left to finish their 8 s
        assert ends_within(process.pid, 5)
        assert not process.is_alive()        # and the pool has reaped it before it was left
    assert time.monotonic() - start < 7.0
    # Nothing was left to run to its end: each task is cancelled, failed with the pool, or never finishes.
    assert not any(f.done() and not f.cancelled() and f.exception() is None for f in [*running, queued])


def test_a_worker_ignores_ctrl_c_and_ends_on_sigterm():
    before, before_term = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    try:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        task_pool.leave_signals_to_the_parent()
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    finally:
        signal.signal(signal.SIGINT, before)
        signal.signal(signal.SIGTERM, before_term)


def _deaf_sleep(seconds: float) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    time.sleep(seconds)


def test_a_worker_deaf_to_sigterm_is_killed():
    start = time.monotonic()
    with pytest.raises(RuntimeError, match="stop"):
        with TaskPool(2, 2, None, "deaf") as pool:
            for _ in range(2):
                pool.submit(_deaf_sleep, 20)
            time.sleep(1.0)
            workers = list(pool.pool._processes.values())
            raise RuntimeError("stop")
    for process in workers:
        assert ends_within(process.pid, 1)
        assert not process.is_alive()
    assert time.monotonic() - start < 20 - TaskPool.TERMINATE_GRACE_S
