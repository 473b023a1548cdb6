"""The simulator's real-time mode (`clock=realtime`) without ROS: the commands, the ticks and how they stop.

A command fills the slot of its step (`arm_sim.realtime_timing.RealtimeLoop`) from the executor thread; step
0's answer starts the wall clock. From then on a tick every Ts integrates the step under the command in time,
or the held law, and publishes the next state: on a thread of its own that sleeps to absolute deadlines
(`arm_sim.realtime_clock.TickClock`) or on a timer the node makes. The ticking stops after the last step, or
at once for a step that diverged or carried the driver's watchdog flag; the executor thread then ends the run,
or gives the last commands a moment to arrive (`Supervisor.close_after`). The tick and the command callback
share the slot and the state, under `lock`.

The node is the `host`: it publishes and it ends the run, every decision is here. It provides
`done` (the run has ended), `advance(law)` (integrate the current step, publish the next state; the run's end
if it diverged), `publish_timing(stamp_ns, values)` (/arm/loop_timing), `finish(code, message)` and
`create_timer(period_s, callback)` (an object with `cancel()`).
"""
from __future__ import annotations

import gc
import time
from collections.abc import Callable

from arm_common import motor_command
from arm_common.cdr import JointStateData
from arm_sim.realtime_clock import TickClock, switch_interval_for
from arm_sim.realtime_timing import RealtimeLoop
from arm_sim.sim_loop import SimLoop
from arm_sim.supervisor import Supervisor

# The wait after the last tick for the commands still under way: 5 periods, at least 50 ms.
CLOSE_PERIODS, CLOSE_AT_LEAST_S = 5, 0.05


class RealtimeRun:
    def __init__(self, loop: SimLoop, supervisor: Supervisor, c: dict, host, lock,
                 on_refused: Callable[[str], None] = lambda text: None):
        """`c`: the sim's validated parameters (arm_sim.parameters); `on_refused` says what scheduling the
        machine refused the clock thread."""
        self.loop, self.supervisor, self.host, self.lock, self.on_refused = loop, supervisor, host, lock, on_refused
        self.Ts, self.collector = c["Ts"], c["realtime_gc"]
        self.on_thread, self.priority, self.cpu = c["realtime_thread"], c["realtime_priority"], c["realtime_cpu"]
        self.slot = RealtimeLoop(c["Ts"], len(loop.plant.motor_names))
        self.clock: TickClock | None = None
        self.timer = None
        self.end: tuple[int, str] | None = None   # why the ticking stopped, for the executor thread to act on
        self.ended_at = 0.0

    def state_published(self) -> None:
        """The state of the current step went out now (its commands' latency counts from here)."""
        self.slot.timing.state_published(self.loop.k, time.monotonic())

    def before_start(self) -> None:
        """realtime_gc, before step 0: what start-up made leaves the collector's scans (a full collection of it
        costs milliseconds), and `disabled`: the collector waits for the run's end."""
        if self.collector != "normal":
            gc.collect()
            gc.freeze()
        if self.collector == "disabled":
            gc.disable()

    def command(self, msg: JointStateData) -> None:
        """A command arrived: queued for its step's tick, or counted stale (late, a copy, not a published step);
        step 0's answer starts the wall clock. Before step 0, after the run and past the last step: ignored."""
        step = msg.stamp_ns // self.loop.ts_ns
        running = self.supervisor.started and not self.host.done and step < self.loop.n_steps
        if not running or (law := self.loop.read(msg)) is None:
            return
        with self.lock:
            now = time.monotonic()
            accepted = self.slot.command(step, law, motor_command.flagged_nodes(msg.name), now, self.loop.k)
        if not accepted:
            self.loop.counts["stale"] += 1
        elif not self.supervisor.free_running:
            self.start_clock(now)

    def start_clock(self, now: float) -> None:
        """The wall clock starts now: the first tick is due a period later."""
        self.supervisor.free_run(now)
        if not self.on_thread:
            self.timer = self.host.create_timer(self.Ts, self.on_timer)
            return
        self.clock = TickClock(self.tick, self.Ts, self.priority, self.cpu, switch_interval_for(self.Ts),
                               on_refused=self.on_refused)
        self.clock.start(now + self.Ts)

    def on_timer(self) -> None:
        if self.tick() is None:
            self.timer.cancel()
            self.after_ticking()

    def tick(self) -> float | None:
        """The tick that ends the current step: integrate it under the law in time (or the held one) and
        publish the next state. Returns the next tick's deadline, or None when the ticking is over (`end`:
        why; the executor thread acts on it in `after_ticking`)."""
        with self.lock:
            if self.host.done or self.supervisor.closing_at is not None:
                return None
            now, step = time.monotonic(), self.loop.k
            law, flagged, timing = self.slot.tick(step, now, self.supervisor.started_at + (step + 1) * self.Ts)
            diverged = self.host.advance(law)
            self.host.publish_timing(step * self.loop.ts_ns, timing)
            if diverged or flagged or self.loop.over:
                self.end = diverged or (self.loop.after_step(flagged, lockstep=False) if flagged else None)
                self.ended_at = now
                return None
            return self.supervisor.started_at + (self.loop.k + 1) * self.Ts

    @property
    def thread_stopped(self) -> bool:
        """The clock's thread has ended (its ticks are over, or one failed): `after_ticking` is due."""
        return self.clock is not None and not self.clock.running

    def after_ticking(self) -> None:
        """On the executor thread, once the ticks stopped: end the run (diverged, or a watchdog's flag), or
        give the last commands a moment to arrive (only then is a missing one lost, not too late). A tick that
        raised fails the node here."""
        if self.clock is not None:
            self.clock.stop()
            failure, self.clock = self.clock.failure, None
            if failure is not None:
                raise failure
        if self.host.done or self.supervisor.closing_at is not None:
            return
        if self.end is not None:
            self.host.finish(*self.end)
        else:
            self.supervisor.close_after(self.ended_at, max(CLOSE_AT_LEAST_S, CLOSE_PERIODS * self.Ts))

    def stop_clock(self) -> None:
        """No tick from now on (the run ends, or a signal stops the node)."""
        if self.clock is not None:
            self.clock.stop()

    def finish(self) -> dict:
        """The run ends: the clock stops, the collector runs again; the timing's /diagnostics values."""
        self.stop_clock()
        if self.collector == "disabled":
            gc.enable()
        return self.slot.timing.summary(self.loop.k)
