"""The real-time clock's own thread (arm_sim.realtime_clock), without ROS."""
import os
import sys
import threading
import time

import pytest

from arm_sim import realtime_clock
from arm_sim.realtime_clock import TickClock, apply_scheduling, switch_interval_for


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
    assert len(ticks) == 5 and not clock.running and clock.failure is None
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


def test_cpu_0_is_a_cpu_like_any_other():
    seen = {}

    def in_thread():
        seen["refused"] = apply_scheduling(0, 0)
        seen["affinity"] = os.sched_getaffinity(0)
    thread = threading.Thread(target=in_thread)
    thread.start()
    thread.join()
    assert seen == {"refused": [], "affinity": {0}}


def test_what_the_machine_refuses_the_clock_thread_is_said_through_on_refused():
    said, done = [], threading.Event()
    clock = TickClock(lambda: done.set(), 0.01, cpu=1023, on_refused=said.append)
    clock.start(time.monotonic())
    assert done.wait(2.0)
    clock.stop()
    assert len(said) == 1 and said[0].startswith("CPU 1023 refused")


def test_a_stopped_clock_ticks_no_more_even_when_it_was_asleep():
    ticks = []
    clock = TickClock(lambda: ticks.append(time.monotonic()) or time.monotonic() + 0.5, 0.5)
    clock.start(time.monotonic() + 0.3)                    # asleep until its first deadline
    time.sleep(0.05)
    clock.stop()                                           # its sleep ends, and it finds itself stopped
    time.sleep(0.5)
    assert ticks == [] and not clock.running and clock.failure is None


def test_a_clock_never_started_stops_quietly_and_keeps_the_switch_interval():
    before = sys.getswitchinterval()
    clock = TickClock(lambda: None, 0.01, switch_interval_s=1e-4)
    clock.stop()
    assert not clock.running and sys.getswitchinterval() == before and clock.deadline is None
    assert realtime_clock.DEFAULT_SWITCH_INTERVAL_S == 0.005


def test_a_deadline_already_past_at_the_start_ticks_at_once_on_the_grid():
    start, due = time.monotonic(), []
    clock = TickClock(lambda: due.append(clock.deadline), 1.0)
    clock.start(start - 0.05)                              # late already, by a twentieth of a period
    deadline = time.monotonic() + 5.0
    while clock.running and time.monotonic() < deadline:
        time.sleep(0.005)
    assert due == pytest.approx([start + 0.95], abs=1e-9)   # the next deadline of its grid still ahead


def test_the_clock_thread_is_a_daemon_named_for_stack_dumps_and_left_as_scheduled_by_default():
    seen, done = {}, threading.Event()

    def on_tick():
        seen.update(name=threading.current_thread().name, daemon=threading.current_thread().daemon,
                    policy=os.sched_getscheduler(0), affinity=os.sched_getaffinity(0))
        done.set()
    said = []
    clock = TickClock(on_tick, 0.01, on_refused=said.append)
    clock.start(time.monotonic())
    assert done.wait(2.0)
    clock.stop()
    assert seen == {"name": "arm-tick-clock", "daemon": True, "policy": os.SCHED_OTHER,
                    "affinity": os.sched_getaffinity(0)} and said == [] and clock.failure is None


def test_the_lowest_fifo_priority_is_asked_for_too():
    seen = {}

    def in_thread():
        seen["refused"] = apply_scheduling(1, -1)
        seen["policy"] = os.sched_getscheduler(0)
    thread = threading.Thread(target=in_thread)
    thread.start()
    thread.join()
    assert seen["policy"] == os.SCHED_FIFO or seen["refused"][0].startswith("SCHED_FIFO 1 refused")


def test_a_refused_priority_says_what_it_needs(monkeypatch):
    def refuse(pid, policy, param):
        raise PermissionError(1, "Operation not permitted")
    monkeypatch.setattr(realtime_clock.os, "sched_setscheduler", refuse)
    assert apply_scheduling(5, -1) == ["SCHED_FIFO 5 refused ([Errno 1] Operation not permitted; it needs "
                                       "CAP_SYS_NICE or an rtprio limit): the clock thread runs at normal priority"]


def test_a_stop_returns_once_the_thread_ended_and_a_tick_may_stop_its_own_clock():
    clock = TickClock(lambda: time.monotonic() + 10.0, 10.0)
    clock.start(time.monotonic() + 0.2)
    clock.stop()
    assert not clock.running                                  # joined: its sleep is over and it saw the stop
    ticks = []

    def stops_itself():
        ticks.append(1)
        itself.stop()                                         # from its own thread: no join of itself
        return time.monotonic()
    itself = TickClock(stops_itself, 0.01)
    itself.start(time.monotonic())
    deadline = time.monotonic() + 2.0
    while itself.running and time.monotonic() < deadline:
        time.sleep(0.005)
    assert ticks == [1] and itself.failure is None and not itself.running


def test_a_tick_that_hangs_holds_the_stop_a_second_at_most():
    started, release = threading.Event(), threading.Event()
    clock = TickClock(lambda: started.set() or release.wait(5.0) and None, 0.01)
    clock.start(time.monotonic())
    assert started.wait(2.0)
    before = time.monotonic()
    clock.stop()
    waited = time.monotonic() - before
    release.set()
    assert 0.95 <= waited < 1.9 and clock.failure is None


class FrozenTime:
    """The clock's time module at one instant: `monotonic()` is `now`; `sleep` only records."""

    def __init__(self, now):
        self.now, self.slept = now, []

    def monotonic(self):
        return self.now

    def sleep(self, seconds):
        self.slept.append(seconds)


def test_a_deadline_that_is_now_is_already_missed_the_tick_goes_on_the_next_ahead(monkeypatch):
    frozen = FrozenTime(100.0)
    monkeypatch.setattr(realtime_clock, "time", frozen)
    due = []
    clock = TickClock(lambda: due.append(clock.deadline), 0.25)
    clock.start(100.0)                                        # due exactly now
    clock._thread.join(2.0)
    assert due == [100.25] and frozen.slept == [0.25]
    frozen.slept, due[:] = [], []
    clock = TickClock(lambda: due.append(clock.deadline), 0.25)
    clock.start(99.375)                                       # 2.5 periods late: ticks at the third deadline
    clock._thread.join(2.0)
    assert due == [100.125] and frozen.slept == [0.125]
