"""The simulator's real-time mode without ROS (arm_sim.realtime_run): commands into their step's slot, ticks
that integrate and publish, and how the ticking ends; a host in place of the node, a one-joint plant."""
import gc
import math
import threading
import time

import numpy as np
import pytest

from arm_common import cdr, messages
from arm_sim.realtime_run import RealtimeRun
from arm_sim.realtime_timing import LOOP_TIMING_NAMES
from arm_sim.sim_loop import SimLoop
from arm_sim.supervisor import START, Supervisor

MS = 1_000_000
read = cdr.joint_state_reader()


class Integrator:
    """x = (θ, ω): ω integrates the current over the step (Ts = 10 ms)."""
    joint_names, motor_names, supports_policy = ("j",), ("m",), True

    def initial_state(self):
        return np.zeros(2)

    def measure(self, x, current):
        return x[0::2], x[1::2], np.asarray(current)

    def step(self, x, law):
        return np.array([x[0] + 0.01 * x[1], x[1] + 0.01 * law.current_at(x, 0.0)[0]])


class Timer:
    def __init__(self, period, callback):
        self.period, self.callback, self.cancelled = period, callback, False

    def cancel(self):
        self.cancelled = True


class Host:
    """What the node does for the run: integrate and publish, keep the timing, end the run, make timers."""

    def __init__(self, loop, supervisor):
        self.loop, self.supervisor, self.done = loop, supervisor, False
        self.laws, self.timings, self.finished, self.timers = [], [], [], []

    def advance(self, law):
        self.laws.append(law)
        self.loop.step(law)
        self.supervisor.progressed(time.monotonic())
        return self.loop.diverged()

    def publish_timing(self, stamp_ns, values):
        self.timings.append((stamp_ns, values))

    def finish(self, code, message):
        self.finished.append((code, message))
        self.done = True

    def create_timer(self, period, callback):
        self.timers.append(Timer(period, callback))
        return self.timers[-1]


def make(duration=0.03, limit=1e4, thread=False, collector="normal", started=True, Ts=0.01):
    c = {"command": "zoh", "system": "toy", "Ts": Ts, "duration": duration, "divergence_limit": limit,
         "realtime_thread": thread, "realtime_priority": 0, "realtime_cpu": -1, "realtime_gc": collector}
    loop = SimLoop(Integrator(), c)
    supervisor = Supervisor((), 0.0, 60.0, 0.5, 10.0, now=time.monotonic(), command_topic="/arm/motor_current")
    if started:
        assert supervisor.poll(time.monotonic(), lambda: True) == START
    host = Host(loop, supervisor)
    run = RealtimeRun(loop, supervisor, c, host, threading.Lock())
    return run, host


def command(step, current, names=("m",)):
    return read(messages.joint_state(step * 10 * MS, names, effort=[current] + [0.0] * (len(names) - 1)))


def test_nothing_is_taken_before_step_0_nor_after_the_run_nor_past_the_last_step():
    run, host = make(started=False)
    run.command(command(0, 1.0))
    assert not run.supervisor.free_running and run.loop.counts["stale"] == 0
    run, host = make()
    run.command(command(3, 1.0))                          # the run has 3 steps: 0, 1, 2
    host.done = True
    run.command(command(0, float("nan")))
    assert run.loop.counts == {"stale": 0, "retransmits": 0} and not run.supervisor.free_running


def test_step_0s_answer_starts_the_wall_clock_on_a_timer_of_the_node():
    run, host = make()
    run.state_published()
    before = time.monotonic()
    run.command(command(0, 1.0))
    (timer,) = host.timers
    assert timer.period == 0.01 and timer.callback == run.on_timer and run.clock is None
    assert run.supervisor.free_running and before <= run.supervisor.started_at <= time.monotonic()
    run.command(command(0, 2.0))                          # a second copy: stale, the clock started once
    assert run.loop.counts["stale"] == 1 and len(host.timers) == 1


def test_each_tick_integrates_its_step_under_the_command_in_time_or_the_held_law():
    run, host = make()
    run.state_published()
    run.command(command(0, 1.0))
    timer = host.timers[0]
    timer.callback()                                      # ends step 0 with 1 A
    run.state_published()                                 # (the host would publish the state of step 1)
    timer.callback()                                      # no command for step 1: 1 A held
    run.command(command(1, 5.0))                          # after its tick: stale, never applied
    assert run.loop.counts["stale"] == 1
    run.state_published()
    run.command(command(2, -1.0))
    timer.callback()
    assert [law.current.tolist() for law in host.laws] == [[1.0], [1.0], [-1.0]]
    assert run.loop.k == 3 and np.allclose(run.loop.x, [0.01 * (0.0 + 0.01 + 0.02), 0.01], rtol=0, atol=1e-15)
    assert [stamp for stamp, _ in host.timings] == [0, 10 * MS, 20 * MS]
    assert all(len(values) == len(LOOP_TIMING_NAMES) for _, values in host.timings)
    assert [values[3] for _, values in host.timings] == [0.0, 1.0, 0.0]        # held
    assert math.isnan(host.timings[1][1][0]) and host.timings[0][1][0] >= 0.0  # no command's latency at step 1


def test_after_the_last_tick_the_run_closes_a_moment_later():
    run, host = make(duration=0.01)
    run.state_published()
    run.command(command(0, 1.0))
    before = time.monotonic()
    host.timers[0].callback()
    assert host.timers[0].cancelled and run.end is None and host.finished == []
    assert before <= run.ended_at and run.supervisor.closing_at == pytest.approx(run.ended_at + 0.05, abs=1e-12)
    assert run.tick() is None and host.laws != [] and len(host.laws) == 1    # closing: no further tick


def test_the_close_waits_five_periods_when_they_are_longer_than_50_ms():
    run, host = make(duration=0.02, Ts=0.02)
    run.ended_at = 3.0
    run.after_ticking()
    assert run.supervisor.closing_at == pytest.approx(3.1)


def test_a_diverged_step_stops_the_ticks_and_ends_the_run_with_exit_3():
    run, host = make(limit=1.0)
    run.state_published()
    run.command(command(0, 500.0))                        # ω = 5 rad/s after the step
    host.timers[0].callback()
    assert host.finished == [(3, "diverged at t=0.010000 s (|x| > 1 or not finite)")]
    assert host.timers[0].cancelled and run.supervisor.closing_at is None


def test_a_command_flagged_by_the_watchdog_ends_the_run_naming_the_silent_node():
    run, host = make()
    run.state_published()
    run.command(command(0, 0.0, names=("m", "watchdog/lqr_pid")))
    host.timers[0].callback()
    assert host.finished == [(4, "lqr_pid stopped answering: the driver's watchdog sent the safe command for "
                                 "t=0.000000 s; run ended")]


def test_no_tick_runs_once_the_run_has_ended():
    run, host = make()
    run.state_published()
    run.command(command(0, 1.0))
    host.done = True
    assert run.tick() is None and host.laws == [] and host.timings == []
    run.after_ticking()
    assert host.finished == [] and run.supervisor.closing_at is None


def test_the_deadlines_follow_the_clocks_start_a_period_apart():
    run, host = make()
    run.state_published()
    run.command(command(0, 1.0))
    start = run.supervisor.started_at
    assert run.tick() == pytest.approx(start + 0.02, abs=1e-12)
    assert run.tick() == pytest.approx(start + 0.03, abs=1e-12)
    assert run.tick() is None and run.end is None      # the last step


def test_on_its_own_thread_the_clock_ticks_the_run_through_and_the_executor_closes_it():
    run, host = make(thread=True)
    run.state_published()
    run.command(command(0, 1.0))
    assert host.timers == [] and run.clock is not None
    deadline = time.monotonic() + 10
    while not run.thread_stopped:
        assert time.monotonic() < deadline
        time.sleep(0.005)
    assert run.loop.k == 3 and len(host.timings) == 3
    run.after_ticking()
    assert run.clock is None and not run.thread_stopped and run.supervisor.closing_at is not None


def test_a_tick_that_raised_fails_the_executor_thread():
    run, host = make(thread=True)

    def broken(law):
        raise ZeroDivisionError("in the plant")
    host.advance = broken
    run.state_published()
    run.command(command(0, 1.0))
    deadline = time.monotonic() + 10
    while not run.thread_stopped:
        assert time.monotonic() < deadline
        time.sleep(0.005)
    with pytest.raises(ZeroDivisionError, match="in the plant"):
        run.after_ticking()


@pytest.mark.parametrize("collector,frozen,enabled", [("normal", False, True), ("frozen", True, True),
                                                      ("disabled", True, False)])
def test_the_collector_before_step_0_and_after_the_run(collector, frozen, enabled):
    run, host = make(collector=collector)
    gc.unfreeze()
    try:
        run.before_start()
        assert (gc.get_freeze_count() > 0) == frozen and gc.isenabled() == enabled
        summary = run.finish()
        assert gc.isenabled()
        assert summary["rt_lost"] == 0 and summary["rt_held"] == 0      # no step ticked
    finally:
        gc.unfreeze()
        gc.enable()


def test_the_summary_counts_the_steps_without_a_command_as_lost():
    run, host = make()
    run.state_published()
    run.command(command(0, 1.0))
    run.tick()
    run.tick()
    summary = run.finish()
    assert summary["rt_lost"] == 1 and summary["rt_held"] == 1 and summary["rt_on_time"] == 1


def test_each_ticks_lateness_counts_from_its_deadline_on_the_clocks_grid():
    run, host = make()
    run.state_published()
    run.command(command(0, 1.0))
    start = run.supervisor.started_at
    for k in range(2):
        before = time.monotonic()
        run.tick()
        after = time.monotonic()
        lateness = host.timings[k][1][1]
        deadline = start + (k + 1) * 0.01
        assert before - deadline <= lateness <= after - deadline


def test_on_its_own_thread_the_first_tick_is_a_period_after_the_start_and_a_stop_ends_the_ticks():
    run, host = make(thread=True, duration=10.0)
    ticked = []
    advance = host.advance
    host.advance = lambda law: ticked.append(time.monotonic()) or advance(law)
    run.state_published()
    run.command(command(0, 1.0))
    start = run.supervisor.started_at
    deadline = time.monotonic() + 10
    while not ticked:
        assert time.monotonic() < deadline
        time.sleep(0.001)
    assert ticked[0] >= start + 0.01
    run.stop_clock()
    count = len(ticked)
    time.sleep(0.05)
    assert len(ticked) == count and not run.clock.running          # joined: no tick after the stop
