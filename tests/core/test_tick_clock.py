"""The real-time clock's own thread (arm_sim.tick_clock), without ROS."""
import os
import sys
import threading
import time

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

    clock = TickClock(on_tick)
    clock.start(deadlines[0])
    assert done.wait(2.0)
    clock.stop()
    assert len(ticks) == 5 and not clock.running
    assert all(t >= d for t, d in zip(ticks, deadlines))   # never early


def test_a_deadline_already_past_is_ticked_at_once():
    ticks = []
    clock = TickClock(lambda: ticks.append(time.monotonic()) and None)
    before = time.monotonic()
    clock.start(before - 1.0)
    clock.stop()
    assert len(ticks) == 1 and ticks[0] - before < 0.5


def test_what_a_tick_raises_is_kept_for_the_executor_thread():
    def on_tick():
        raise ZeroDivisionError("in the tick")
    clock = TickClock(on_tick)
    clock.start(time.monotonic())
    clock.stop()
    assert isinstance(clock.failure, ZeroDivisionError) and not clock.running


def test_the_switch_interval_is_shortened_while_it_runs_and_restored_after():
    before = sys.getswitchinterval()
    release = threading.Event()
    clock = TickClock(lambda: None if release.wait(2.0) else None, switch_interval_s=switch_interval_for(1e-3))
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
