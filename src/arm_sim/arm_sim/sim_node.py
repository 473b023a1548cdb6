"""`sim`: the simulator node, an rclpy adapter. One step: publish /clock and /joint_states for t_k, wait for
the motor command stamped t_k, integrate over [t_k, t_k+1), go on (`arm_sim.sim_loop`); when step 0 goes,
a state is re-sent or the run is given up: `arm_sim.supervisor`; clock=realtime: `arm_sim.realtime`, its
ticks on a thread of their own (`arm_sim.tick_clock`) or an rclpy timer.
"""
from __future__ import annotations

import gc
import json
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from arm_common import cdr, commands, messages, system
from arm_common.diagnostics import ERROR, OK, diagnostic_array
from arm_common.node_runtime import RUN_QOS, STATUS_QOS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_sim import supervisor as sv
from arm_sim.display_publisher import DisplayPublisher
from arm_sim.parameters import sim_schema
from arm_sim.realtime import LOOP_TIMING_NAMES, RealtimeLoop
from arm_sim.sim_loop import SimLoop, UnsupportedCommand
from arm_sim.tick_clock import TickClock, switch_interval_for


class SimNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("sim", **node_options)
        chosen = self._parameter_overrides.get("system")
        try:
            c = self.cfg = declare_parameters(self, sim_schema(chosen.value if chosen is not None else "flex2"))
            chosen_system = system.get(c["system"])
            self.loop = SimLoop(chosen_system.make_plant(c), c, self.get_logger().error)
        except system.UnknownSystem as err:
            raise NodeStartError(f"sim: parameter 'system' = {chosen.value!r} is invalid: {err}") from err
        except UnsupportedCommand as err:
            raise NodeStartError(f"sim: {err}") from err
        if not isinstance(_json_or_none(c["run_settings"]), dict):
            raise NodeStartError(f"sim: parameter 'run_settings' = {c['run_settings']!r} is invalid: allowed "
                                 "a JSON object (the scenario's settings)")
        self.clock_pub = self.create_publisher(Clock, "/clock", RUN_QOS)
        self.state_pub = self.create_publisher(JointState, "/joint_states", RUN_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", STATUS_QOS)
        self.display = DisplayPublisher.for_sim(self, chosen_system, c, self.loop.plant)   # None: no 3D view
        self.supervisor = sv.Supervisor.from_config(c, time.monotonic(), commands.command_topic(c["command"]))
        self.subscribe_joint_states(self.supervisor.command_topic, self.on_command)
        self.subscribe_ready(self.supervisor.announced.__setitem__)
        self.create_timer(0.02, self.on_poll)
        self.rt = RealtimeLoop(c["Ts"], len(self.loop.plant.motor_names)) if c["clock"] == "realtime" else None
        self.timing_pub = None if self.rt is None else self.create_publisher(JointState, "/arm/loop_timing", RUN_QOS)
        # Real time: the wall clock, started by step 0's command; the tick and the command callback share
        # the command slot and the state (the tick may run on the clock's own thread).
        self.tick_timer = self.tick_clock = None
        self.rt_lock = threading.Lock()
        self.tick_end: tuple | None = None        # why the ticking stopped, for the executor thread to act on
        self.tick_ended_at = 0.0

    def publish_state(self, current=None):
        if self.rt is not None:
            self.rt.timing.state_published(self.loop.k, time.monotonic())
        self.clock_pub.publish(cdr.encode_clock(self.loop.t_ns))
        self.state_pub.publish(self.loop.state_message(current))
        if self.display is not None:
            self.display.on_state(self.loop.k, self.loop.x, current)

    def on_poll(self):
        if self.done:
            return
        now = time.monotonic()
        if self.supervisor.progress_due(now):
            print(f"progress {self.loop.k}/{self.loop.n_steps}", flush=True)
        action = self.supervisor.poll(now, lambda: self.supervisor.loop_ready(
            self.count_publishers(self.supervisor.command_topic), self.matched_readers(self.state_pub),
            (self.get_name(), self.own_announcement())))
        self.loop.counts["retransmits"] += action == sv.RETRANSMIT
        if action == sv.START:   # the launcher reads this line: start-up is over, stepping begins
            print(f"progress 0/{self.loop.n_steps}", flush=True)
            if self.rt is not None:
                self.tame_collector()
        if action in (sv.START, sv.RETRANSMIT):
            with self.rt_lock:
                self.publish_state()
        elif action is not None:
            self.finish(*self.supervisor.ending(action, self.loop.k * self.cfg["Ts"], self.get_node_names()))
        elif self.tick_clock is not None and not self.tick_clock.running:
            self.after_ticking()

    def tame_collector(self) -> None:
        """realtime_gc: before the wall clock starts, what start-up made leaves the collector's scans (a full
        collection of it costs milliseconds), and `disabled`: the collector waits for the run's end."""
        if self.cfg["realtime_gc"] != "normal":
            gc.collect()
            gc.freeze()
        if self.cfg["realtime_gc"] == "disabled":
            gc.disable()

    def on_command(self, msg: cdr.JointStateData):
        if self.rt is not None:
            return self.on_realtime_command(msg)
        if self.loop.accepts(msg.stamp_ns, running=self.supervisor.started and not self.done) and \
                (law := self.loop.read(msg)) is not None:
            end = self.advance(law) or self.loop.after_step(commands.flagged_nodes(msg.name))
            if end is not None:
                self.finish(*end)

    def advance(self, law) -> tuple[int, str] | None:
        """Integrate the current step under `law` and publish the next state; the run's end if it diverged."""
        applied = self.loop.step(law)
        self.supervisor.progressed(time.monotonic())
        self.publish_state(applied)
        return self.loop.diverged()

    def on_realtime_command(self, msg: cdr.JointStateData):
        step = msg.stamp_ns // self.loop.ts_ns
        running = self.supervisor.started and not self.done and step < self.loop.n_steps
        if not running or (law := self.loop.read(msg)) is None:
            return
        with self.rt_lock:
            now = time.monotonic()
            accepted = self.rt.command(step, law, commands.flagged_nodes(msg.name), now, self.loop.k)
        if not accepted:
            self.loop.counts["stale"] += 1
        elif not self.supervisor.free_running:
            self.start_clock(now)   # step 0 is answered: the wall clock starts

    def start_clock(self, now: float) -> None:
        c = self.cfg
        self.supervisor.free_run(now)
        if not c["realtime_thread"]:
            self.tick_timer = self.create_timer(c["Ts"], self.on_timer_tick)
            return
        self.tick_clock = TickClock(self.tick, c["Ts"], c["realtime_priority"], c["realtime_cpu"],
                                    switch_interval_for(c["Ts"]), on_refused=self.get_logger().warning)
        self.tick_clock.start(now + c["Ts"])

    def on_timer_tick(self):
        if self.tick() is None:
            self.tick_timer.cancel()
            self.after_ticking()

    def tick(self) -> float | None:
        """The tick that ends the current step: integrate it under the law in time (or the held one) and
        publish the next state. Returns the next tick's deadline, or None when the ticking is over
        (`tick_end`: why; the executor thread acts on it in `after_ticking`)."""
        with self.rt_lock:
            if self.done or self.supervisor.closing_at is not None:
                return None
            now, step, Ts = time.monotonic(), self.loop.k, self.cfg["Ts"]
            law, flagged, timing = self.rt.tick(step, now, self.supervisor.started_at + (step + 1) * Ts)
            diverged = self.advance(law)
            self.timing_pub.publish(messages.joint_state(step * self.loop.ts_ns, LOOP_TIMING_NAMES, effort=timing))
            if diverged or flagged or self.loop.over:
                self.tick_end = diverged or (self.loop.after_step(flagged, lockstep=False) if flagged else None)
                self.tick_ended_at = now
                return None
            return self.supervisor.started_at + (self.loop.k + 1) * Ts

    def after_ticking(self) -> None:
        """On the executor thread, once the ticks stopped: end the run (diverged, or a watchdog's flag), or
        give the last commands a moment to arrive (only then is a missing one lost, not too late)."""
        if self.tick_clock is not None:
            self.tick_clock.stop()
            failure, self.tick_clock = self.tick_clock.failure, None
            if failure is not None:
                raise failure
        if self.done or self.supervisor.closing_at is not None:
            return
        if self.tick_end is not None:
            self.finish(*self.tick_end)
        else:
            self.supervisor.close_after(self.tick_ended_at, max(0.05, 5 * self.cfg["Ts"]))

    def close(self, ack_timeout_s: float = 3.0) -> None:
        if self.tick_clock is not None:   # a signal stopped the run: no tick publishes on a closing node
            self.tick_clock.stop()
        super().close(ack_timeout_s)

    def exit_code_when_stopped(self) -> int:
        return self.exit_code if self.done else 130   # stopped before the run ended: it did not complete

    def finish(self, code: int, message: str):
        if self.done:   # once: composed, the timers keep firing while the recorder drains
            return
        if self.tick_clock is not None:   # stopped before its run's end (no answer, a signal)
            self.tick_clock.stop()
        if self.rt is not None and self.cfg["realtime_gc"] == "disabled":
            gc.enable()
        values = self.loop.final_values(code, self.supervisor.wall_s(time.monotonic()), self.malformed_counts(),
                                        self.rt.timing.summary(self.loop.k) if self.rt is not None else {})
        level = OK if code == 0 else ERROR
        self.diag_pub.publish(diagnostic_array("sim", "arm_sim", level, message, self.loop.t_ns, values))
        (self.get_logger().info if code == 0 else self.get_logger().error)(
            f"{message}; " + ", ".join(f"{k}={v}" for k, v in values.items()))
        print(f"{sv.END_OF_RUN} {code}", flush=True)   # the launcher reads this line: shutdown begins
        self.exit_code, self.done = code, True


def _json_or_none(text: str):
    try:
        return json.loads(text)
    except ValueError:
        return None


main = main_for(SimNode)
