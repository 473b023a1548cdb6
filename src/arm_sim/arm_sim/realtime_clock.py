"""The real-time clock's own thread (`clock=realtime`): no ROS, unit-tested on its own.

An rclpy timer's callback waits in the executor's queue behind every other callback of its process (in the
composed layout: the controllers, the driver and the recorder), so the tick comes late whenever a step's
callbacks take longer than the slack. This thread sleeps to absolute deadlines instead and runs the tick
itself, preempting the executor thread: the interpreter hands its lock (the GIL) over every
`switch_interval_s` rather than every 5 ms, and the thread can be given SCHED_FIFO and a CPU of its own,
where the machine allows it.
"""
from __future__ import annotations

import os
import sys
import threading
import time
from typing import Callable

# How often a running thread offers the GIL to a waiting one, in real time: a tenth of a period at most.
DEFAULT_SWITCH_INTERVAL_S = 0.005


def switch_interval_for(Ts: float) -> float:
    return min(DEFAULT_SWITCH_INTERVAL_S, Ts / 10)


def apply_scheduling(priority: int, cpu: int) -> list[str]:
    """Give the calling thread SCHED_FIFO at `priority` (0: leave it) and pin it to `cpu` (-1: leave it).
    Returns what could not be done, one sentence each (the machine's refusal is not the run's failure)."""
    refused = []
    if cpu >= 0:
        try:
            os.sched_setaffinity(0, {cpu})   # 0: the calling thread, on Linux
        except (OSError, ValueError) as err:
            refused.append(f"CPU {cpu} refused ({err}): the clock thread runs on any CPU")
    if priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except (OSError, AttributeError) as err:
            refused.append(f"SCHED_FIFO {priority} refused ({err}; it needs CAP_SYS_NICE or an rtprio limit): "
                           "the clock thread runs at normal priority")
    return refused


class TickClock:
    """Calls `on_tick()` at each deadline it returns, until it returns None or `stop()` is called.

    `on_tick` runs on this thread: it must take its own lock against the executor's callbacks; `deadline` is
    the one the running tick was due at (after any skip). A deadline
    already past when the tick is over is an overrun: the ticks it missed are skipped, to the next deadline
    `period` apart that is still ahead, as an rcl timer skips them. Catching up instead would run tick after
    tick and starve the executor thread of the GIL (its commands then never arrive: seen in one process).
    """

    def __init__(self, on_tick: Callable[[], float | None], period: float, priority: int = 0, cpu: int = -1,
                 switch_interval_s: float = DEFAULT_SWITCH_INTERVAL_S,
                 on_refused: Callable[[str], None] = lambda text: None):
        self._on_tick, self._period, self._priority, self._cpu = on_tick, period, priority, cpu
        self._switch_interval_s, self._on_refused = switch_interval_s, on_refused
        self._stopped = threading.Event()
        self._thread: threading.Thread | None = None
        self._previous_switch_interval = sys.getswitchinterval()
        self.failure: BaseException | None = None   # what on_tick raised, for the executor thread to re-raise
        self.deadline: float | None = None          # what the running tick was due at

    def start(self, first_deadline: float) -> None:
        sys.setswitchinterval(self._switch_interval_s)
        self._thread = threading.Thread(target=self._run, args=(first_deadline,), name="arm-tick-clock", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """No tick from now on. From another thread, waits for a tick under way, a second at most (a hung tick
        must not hold the node's close)."""
        self._stopped.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)
        sys.setswitchinterval(self._previous_switch_interval)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _run(self, deadline: float) -> None:
        for sentence in apply_scheduling(self._priority, self._cpu):
            self._on_refused(sentence)
        try:
            while deadline is not None and not self._stopped.is_set():
                late = time.monotonic() - deadline
                if late >= 0:
                    deadline += (late // self._period + 1) * self._period
                time.sleep(max(0.0, deadline - time.monotonic()))   # CPython ≥ 3.11: clock_nanosleep
                if self._stopped.is_set():
                    return
                self.deadline = deadline
                deadline = self._on_tick()
        except BaseException as err:   # handed to the executor thread: a failed tick fails the node
            self.failure = err
