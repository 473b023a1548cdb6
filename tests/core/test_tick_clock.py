"""The real-time clock's own thread (arm_sim.tick_clock), without ROS."""
import os
import sys
import threading
import time

import pytest

from arm_sim.tick_clock import TickClock, apply_scheduling, switch_interval_for


def test_it_ticks_at_the_deadlines_it_is_given_until_told_none():
    start = time.monotonic()
    deadlines = [start + 0.01 * k for k in range(1, 6)]
    ticks, done = [], threading.Event()

    def on_tick():
        ticks.append(time.monotonic())
        if len(ticks) == len(deadlines):
            done.set()
            return None
        return deadlines[len(ticks)]

    clock = TickClock(on_tick, 0.01)
    clock.start(deadlines[0])
    assert done.wait(2.0)
    clock.stop()
    assert len(ticks) == 5 and not clock.running
    assert all(t >= d for t, d in zip(ticks, deadlines))   # never early


def test_an_overrun_skips_the_missed_ticks_to_the_next_deadline_ahead_on_the_grid():
    period, ticks, done = 0.02, [], threading.Event()
    start = time.monotonic()

    due = []

    def on_tick():
        ticks.append(time.monotonic())
        due.append(clock.deadline)
        if len(ticks) == 1:
            time.sleep(2.5 * period)       # an overrun: the deadlines start + 2p and start + 3p pass meanwhile
            return start + 2 * period
        done.set()
        return None

    clock = TickClock(on_tick, period)
    clock.start(start + period)
    assert done.wait(2.0)
    clock.stop()
    assert len(ticks) == 2
    # Not at once (catching up), but at start + 4p: the first deadline of the grid still ahead.
    assert ticks[1] >= start + 4 * period and ticks[1] - ticks[0] >= 2.5 * period
    # The tick knows the deadline it was due at, the skip included.
    assert due == pytest.approx([start + period, start + 4 * period], abs=1e-9)


def test_what_a_tick_raises_is_kept_for_the_executor_thread():
    def on_tick():
        raise ZeroDivisionError("in the tick")
    clock = TickClock(on_tick, 0.01)
    clock.start(time.monotonic() + 0.01)
    deadline = time.monotonic() + 2.0
    while clock.running and time.monotonic() < deadline:   # the failed tick ends the thread by itself
        time.sleep(0.005)
    assert isinstance(clock.failure, ZeroDivisionError) and not clock.running
    clock.stop()


def test_the_switch_interval_is_shortened_while_it_runs_and_restored_after():
    before = sys.getswitchinterval()
    release = threading.Event()
    clock = TickClock(lambda: None if release.wait(2.0) else None, 0.01,
                      switch_interval_s=switch_interval_for(1e-3))
    clock.start(time.monotonic())
    assert abs(sys.getswitchinterval() - 1e-4) < 1e-9
    release.set()
    clock.stop()
    assert sys.getswitchinterval() == before
    assert switch_interval_for(0.1) == 0.005   # never longer than CPython's default


def test_a_cpu_the_machine_has_not_is_refused_in_a_sentence_and_nothing_else_changes():
    affinity = os.sched_getaffinity(0)
    refused = []
    thread = threading.Thread(target=lambda: refused.extend(apply_scheduling(0, 1023)))
    thread.start()
    thread.join()
    assert len(refused) == 1 and refused[0].startswith("CPU 1023 refused") and "any CPU" in refused[0]
    assert os.sched_getaffinity(0) == affinity
    assert apply_scheduling(0, -1) == []


def test_sched_fifo_is_taken_by_the_clock_thread_alone_or_refused_in_a_sentence():
    seen = {}

    def in_thread():
        seen["refused"] = apply_scheduling(10, -1)
        seen["policy"] = os.sched_getscheduler(0)
    thread = threading.Thread(target=in_thread)
    thread.start()
    thread.join()
    if seen["refused"]:   # a machine without CAP_SYS_NICE: said, and the thread stays as it was
        assert "SCHED_FIFO 10 refused" in seen["refused"][0] and seen["policy"] == os.SCHED_OTHER
    else:
        assert seen["policy"] == os.SCHED_FIFO
    assert os.sched_getscheduler(0) == os.SCHED_OTHER   # the caller's own thread is untouched
