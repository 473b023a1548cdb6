"""`sim`: the lockstep simulator node (a thin rclpy adapter around the plant and its stepper).

One step: publish /clock and /joint_states for t_k, wait for the motor command stamped t_k (a current on
/arm/motor_current in `zoh` mode, the law on /arm/motor_command in `policy` mode), integrate over
[t_k, t_k+1), go on. A command with another stamp is stale: ignored and counted. No answer within
`retransmit_s`: the state is sent again (downstream nodes answer duplicates from their cache); within
`answer_timeout_s`: the run ends, naming the nodes that left the graph.

clock=realtime: once the loop is closed (step 0 is answered, waited for as in lockstep) the sim ticks on
the wall clock every Ts and never waits; a command that misses its tick is not applied (the last one goes
on), and /arm/loop_timing records each step's command latency, the tick's lateness and the period
(`arm_sim.realtime`).
"""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from arm_common import cdr, messages
from arm_common.motor_law import MotorLaw
from arm_common.node_runtime import RUN_QOS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_common import system
from arm_sim.divergence import DivergenceCheck
from arm_sim.parameters import sim_schema
from arm_sim.realtime import LoopTiming

EXIT_DIVERGED = 3
EXIT_NO_ANSWER = 4


def diagnostic(node_name: str, level: bytes, message: str, t_ns: int, values: dict) -> DiagnosticArray:
    arr = DiagnosticArray()
    arr.header.stamp.sec, arr.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    status = DiagnosticStatus(level=level, name=node_name, message=message, hardware_id="arm_sim")
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    arr.status = [status]
    return arr


def watchdog_flags(msg: cdr.JointStateData) -> list[str]:
    """The nodes a command's ``watchdog/<node>`` entries name (the driver's safe command)."""
    return [n.split("/", 1)[1] for n in msg.name if n.startswith("watchdog/")]


class SimNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("sim", **node_options)
        chosen = self._parameter_overrides.get("system")
        try:
            schema = sim_schema(chosen.value if chosen is not None else "flex2")
        except system.UnknownSystem as err:
            raise NodeStartError(f"sim: parameter 'system' = {chosen.value!r} is invalid: {err}") from err
        self.cfg = declare_parameters(self, schema)
        c = self.cfg
        self.plant = system.get(c["system"]).make_plant(c)
        self.divergence = DivergenceCheck(c["divergence_limit"])
        if c["command"] == "policy" and not self.plant.supports_policy:
            raise NodeStartError(f"sim: parameter 'command' = 'policy' is invalid for system {c['system']!r}: "
                                 "allowed 'zoh'")
        self.ts_ns = int(round(c["Ts"] * 1e9))
        self.n_steps = int(round(c["duration"] / c["Ts"]))
        self.k = 0
        self.x = self.plant.initial_state()
        self.counts = {"stale": 0, "retransmits": 0}
        self.clock_pub = self.create_publisher(Clock, "/clock", RUN_QOS)
        self.state_pub = self.create_publisher(JointState, "/joint_states", RUN_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", RUN_QOS)
        topic = "/arm/motor_command" if c["command"] == "policy" else "/arm/motor_current"
        self.command_topic = topic
        self.subscribe_joint_states(topic, self.on_command)
        self.wait_for = [n for n in c["wait_for_nodes"].split(",") if n]
        self.ready_nodes: set[str] = set()        # the nodes that announced themselves (arm_common.readiness)
        self.subscribe_ready(lambda name, _topics: self.ready_nodes.add(name))
        self.started = False
        self.ready_at: float | None = None   # when ready() first held (step 0 follows after the settle)
        self.t_start = time.monotonic()
        self.last_progress = time.monotonic()
        self.wall_start = None
        self.last_report = time.monotonic()
        self.poll = self.create_timer(0.02, self.on_poll)
        self.realtime = c["clock"] == "realtime"
        if self.realtime:
            self.timing = LoopTiming(c["Ts"])
            self.timing_pub = self.create_publisher(JointState, "/arm/loop_timing", RUN_QOS)
            self.next_law: MotorLaw | None = None     # the command for the step being filled
            self.next_silent: list[str] = []          # the nodes its watchdog flags name
            self.held_law: MotorLaw | None = None     # the last one applied
            self.closing_at: float | None = None
            self.tick_timer = None                    # the wall clock: started by step 0's command

    # -- lockstep -------------------------------------------------------------------------------------
    def t_ns(self, k: int) -> int:
        return k * self.ts_ns

    def publish_state(self, current=None):
        t = self.t_ns(self.k)
        if self.realtime:
            self.timing.state_published(self.k, time.monotonic())
        self.clock_pub.publish(cdr.encode_clock(t))
        if current is None:
            current = np.zeros(len(self.plant.motor_names))
        position, velocity, effort = self.plant.measure(self.x, current)
        self.state_pub.publish(messages.joint_state(t, self.plant.joint_names, position, velocity, effort))

    def ready(self) -> bool:
        if any(n not in self.ready_nodes for n in self.wait_for):
            return False
        if self.wait_for and self.count_publishers(self.command_topic) < 1:
            return False
        return not self.wait_for or self.state_pub.get_subscription_count() >= 1

    def on_poll(self):
        if self.done:
            return
        now = time.monotonic()
        if not self.started:
            if self.ready_at is None and self.ready():
                self.ready_at = now
            if self.ready_at is not None and now - self.ready_at >= self.cfg["start_settle_s"]:
                self.started = True
                self.wall_start = self.last_progress = now
                self.publish_state()
            elif self.ready_at is None and now - self.t_start > self.cfg["start_timeout_s"]:
                missing = set(self.wait_for) - self.ready_nodes
                absent = sorted(missing - set(self.get_node_names()))
                self.finish(EXIT_NO_ANSWER, f"nodes never ready: {', '.join(sorted(missing))} (not in the graph: "
                                            f"{', '.join(absent) or 'none'})")
            return
        if now - self.last_report > 0.5:
            self.last_report = now
            print(f"progress {self.k}/{self.n_steps}", flush=True)
        if self.realtime and self.tick_timer is not None:
            if self.closing_at is not None and now >= self.closing_at:
                self.finish(0, "run complete (realtime)")
            return
        idle = now - self.last_progress
        if idle > self.cfg["answer_timeout_s"]:
            gone = sorted(set(self.wait_for) - set(self.get_node_names()))
            who = f"nodes gone: {', '.join(gone)}" if gone else "every node is still in the graph"
            self.finish(EXIT_NO_ANSWER, f"no command on {self.command_topic} for t={self.k * self.cfg['Ts']:.6f} s "
                                        f"within {self.cfg['answer_timeout_s']} s ({who})")
        elif idle > self.cfg["retransmit_s"] * (1 + self.counts.get("_retries_this_step", 0)):
            self.counts["retransmits"] += 1
            self.counts["_retries_this_step"] = self.counts.get("_retries_this_step", 0) + 1
            self.publish_state()

    def on_command(self, msg: cdr.JointStateData):
        if self.realtime:
            self.on_realtime_command(msg)
            return
        if not self.started or self.done or msg.stamp_ns != self.t_ns(self.k):
            self.counts["stale"] += 1
            return
        law = self.decode_command(msg)
        if law is None:
            return
        silent = watchdog_flags(msg)
        self.advance(law)
        if self.done:
            return
        if silent:
            self.end_on_watchdog(silent)
        elif self.k >= self.n_steps:
            self.finish(0, "run complete")

    def end_on_watchdog(self, silent: list[str]) -> None:
        self.finish(EXIT_NO_ANSWER, f"{', '.join(silent)} stopped answering: the driver's watchdog sent the safe "
                                    f"command for t={(self.k - 1) * self.cfg['Ts']:.6f} s; run ended")

    def decode_command(self, msg: cdr.JointStateData) -> MotorLaw | None:
        """The command's law, or None (counted) when it is malformed or not finite."""
        try:
            if self.cfg["command"] == "policy":
                law = messages.law_from_message(msg, self.plant.joint_names, self.plant.motor_names)
            else:
                law = MotorLaw(current=messages.currents(msg, self.plant.motor_names))
        except (KeyError, IndexError) as err:
            self.counts["stale"] += 1
            self.get_logger().error(f"malformed command ignored: missing {err}")
            return None
        if not np.all(np.isfinite(law.current)):
            # The driver never sends these; a command that is not finite must still not reach the plant.
            self.counts["rejected_non_finite"] = self.counts.get("rejected_non_finite", 0) + 1
            return None
        return law

    def advance(self, law: MotorLaw) -> None:
        """Integrate the current step under `law` and publish the next state (or end a diverged run)."""
        applied = law.current_at(self.x, 0.0)
        self.x = self.plant.step(self.x, law)
        self.k += 1
        self.last_progress = time.monotonic()
        self.counts["_retries_this_step"] = 0
        if self.divergence.diverged(self.x):
            self.publish_state(applied)
            self.finish(EXIT_DIVERGED, self.divergence.describe(self.k * self.cfg["Ts"]))
            return
        self.publish_state(applied)

    # -- realtime -------------------------------------------------------------------------------------
    def on_realtime_command(self, msg: cdr.JointStateData):
        step = msg.stamp_ns // self.ts_ns
        law = self.decode_command(msg) if self.started and not self.done and step < self.n_steps else None
        if law is None:
            return
        now = time.monotonic()
        if self.timing.command_arrived(step, now, self.k) and self.next_law is None:
            self.next_law, self.next_silent = law, watchdog_flags(msg)
            if self.tick_timer is None:
                self.start_wall_clock(now)
        else:
            self.counts["stale"] += 1

    def start_wall_clock(self, now: float) -> None:
        # Only now is every node of the loop matched and answering: a clock started before (at the graph's
        # readiness) would run the arm open-loop while a slow controller still starts, and the driver's
        # watchdog, armed by the first answered step, would not cover it.
        self.wall_start = now
        self.tick_timer = self.create_timer(self.cfg["Ts"], self.on_tick)

    def on_tick(self):
        if self.done or self.closing_at is not None:
            return
        now = time.monotonic()
        law, held = self.next_law, self.next_law is None
        silent = [] if held else self.next_silent
        if held:
            law = self.held_law if self.held_law is not None else MotorLaw(current=np.zeros(len(self.plant.motor_names)))
            if law.has_feedback:   # the drive goes on executing the old law: its reference moves on
                law = replace(law, reference=law.reference + law.reference_rate * self.cfg["Ts"])
        step = self.k
        latency, lateness, period = self.timing.tick(step, now, self.wall_start + (step + 1) * self.cfg["Ts"], held)
        self.next_law, self.held_law = None, law
        self.advance(law)
        self.timing_pub.publish(messages.joint_state(self.t_ns(step), ["latency_s", "tick_late_s", "period_s", "held"],
                                                     effort=[latency, lateness, period, float(held)]))
        if self.done:
            return
        if silent:
            self.tick_timer.cancel()
            self.end_on_watchdog(silent)
            return
        if self.k >= self.n_steps:
            self.tick_timer.cancel()
            # Give the last commands a moment to arrive: only then is a missing one lost, not too late.
            self.closing_at = now + max(0.05, 5 * self.cfg["Ts"])

    def finish(self, code: int, message: str):
        if self.done:   # once: composed, the timers keep firing while the recorder drains
            return
        wall = 0.0 if self.wall_start is None else time.monotonic() - self.wall_start
        level = DiagnosticStatus.OK if code == 0 else DiagnosticStatus.ERROR
        values = {"steps": self.k, "final_stamp_ns": self.t_ns(self.k), "wall_s": f"{wall:.3f}",
                  "steps_per_s": f"{self.k / wall:.1f}" if wall > 0 else "0", "exit_code": code,
                  **{k: v for k, v in self.counts.items() if not k.startswith("_")}, **self.malformed_counts(),
                  **(self.timing.summary(self.k) if self.realtime else {}),
                  **getattr(self.plant, "statistics", lambda: {})()}
        self.diag_pub.publish(diagnostic("sim", level, message, self.t_ns(self.k), values))
        (self.get_logger().info if code == 0 else self.get_logger().error)(
            f"{message}; " + ", ".join(f"{k}={v}" for k, v in values.items()))
        self.exit_code = code
        self.done = True

main = main_for(SimNode)
