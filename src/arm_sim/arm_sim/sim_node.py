"""`sim`: the simulator node, an rclpy adapter. One step: publish /clock and /joint_states for t_k, wait for
the motor command stamped t_k, integrate over [t_k, t_k+1), go on (`arm_sim.sim_loop`); when step 0 goes,
a state is re-sent or the run is given up: `arm_sim.supervisor`; clock=realtime: `arm_sim.realtime_run`.
"""
from __future__ import annotations

import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from arm_common import cdr, messages, motor_command, system
from arm_common.diagnostics import ERROR, OK, diagnostic_array
from arm_common.errors import EXIT_INTERRUPTED
from arm_common.node_runtime import (ROBOT_DESCRIPTION_QOS, RUN_QOS, STATUS_QOS, LockstepNode, NodeStartError,
                                     declare_parameters, main_for)
from arm_common.parameters import ParameterError
from arm_sim import supervisor as sv
from arm_sim.display_publisher import DisplayPublisher
from arm_sim.parameters import check_run_settings, sim_schema
from arm_sim.realtime_run import RealtimeRun
from arm_sim.realtime_timing import LOOP_TIMING_NAMES
from arm_sim.sim_loop import SimLoop, UnsupportedCommand


class SimNode(LockstepNode):
    ends_with_run = False   # it ends the run itself
    def __init__(self, **node_options):
        super().__init__("sim", **node_options)
        chosen = self._parameter_overrides.get("system")
        try:
            c = self.cfg = declare_parameters(self, sim_schema(chosen.value if chosen is not None else "flex2"))
            chosen_system = system.get(c["system"])
            self.loop = SimLoop(chosen_system.make_plant(c), c, self.get_logger().error)
            check_run_settings(c)
        except system.UnknownSystem as err:
            raise NodeStartError(f"sim: parameter 'system' = {chosen.value!r} is invalid: {err}") from err
        except (UnsupportedCommand, ParameterError) as err:
            raise NodeStartError(f"sim: {err}") from err
        self.clock_pub = self.create_publisher(Clock, "/clock", RUN_QOS)
        self.state_pub = self.create_publisher(JointState, "/joint_states", RUN_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", STATUS_QOS)
        self.check_joints(chosen_system)
        self.publish_robot_description(chosen_system.description_text(c))
        self.display = DisplayPublisher.for_sim(self, chosen_system, c, self.loop.plant)   # None: no 3D view
        self.supervisor = sv.Supervisor.from_config(c, time.monotonic(), motor_command.command_topic(c["command"]))
        self.subscribe_joint_states(self.supervisor.command_topic, self.on_command)
        self.subscribe_ready(self.supervisor.announced.__setitem__)
        self.create_timer(0.02, self.on_poll)
        self.state_lock = threading.Lock()   # real time: the tick may publish from the clock's own thread
        self.realtime = None
        if c["clock"] == "realtime":
            self.realtime = RealtimeRun(self.loop, self.supervisor, c, self, self.state_lock,
                                        on_refused=self.get_logger().warning)
            self.timing_pub = self.create_publisher(JointState, "/arm/loop_timing", RUN_QOS)

    def check_joints(self, chosen_system) -> None:
        """A URDF in place of a system's own model must publish the joints the system's nodes read."""
        plant, wanted = self.loop.plant, chosen_system.joint_names
        if self.cfg["urdf"] and wanted and tuple(plant.joint_names) != tuple(wanted):
            raise NodeStartError(f"sim: parameter 'urdf' = {self.cfg['urdf']!r} is invalid: its joints "
                                 f"{list(plant.joint_names)} are not {chosen_system.name}'s {list(wanted)}")

    def publish_robot_description(self, text: str | None) -> None:
        """The URDF of the simulated arm, latched, as robot_state_publisher gives it."""
        if text is None:
            return
        from std_msgs.msg import String
        self.robot_description_pub = self.create_publisher(String, "/robot_description", ROBOT_DESCRIPTION_QOS)
        self.robot_description_pub.publish(String(data=text))

    def publish_state(self, current=None):
        if self.realtime is not None:
            self.realtime.state_published()
        self.clock_pub.publish(cdr.encode_clock(self.loop.t_ns))
        self.state_pub.publish(self.loop.state_message(current))
        if self.display is not None:
            self.display.on_state(self.loop.k, self.loop.x, current)

    def publish_timing(self, stamp_ns: int, values) -> None:
        self.timing_pub.publish(messages.joint_state(stamp_ns, LOOP_TIMING_NAMES, effort=values))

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
            if self.realtime is not None:
                self.realtime.before_start()
        if action in (sv.START, sv.RETRANSMIT):
            with self.state_lock:
                self.publish_state()
        elif action is not None:
            self.finish(*self.supervisor.ending(action, self.loop.k * self.cfg["Ts"], self.get_node_names()))
        elif self.realtime is not None and self.realtime.thread_stopped:
            self.realtime.after_ticking()

    def on_command(self, msg: cdr.JointStateData):
        if self.realtime is not None:
            return self.realtime.command(msg)
        if self.loop.accepts(msg.stamp_ns, running=self.supervisor.started and not self.done) and \
                (law := self.loop.read(msg)) is not None:
            end = self.advance(law) or self.loop.after_step(motor_command.flagged_nodes(msg.name))
            if end is not None:
                self.finish(*end)

    def advance(self, law) -> tuple[int, str] | None:
        """Integrate the current step under `law` and publish the next state; the run's end if it diverged."""
        applied = self.loop.step(law)
        self.supervisor.progressed(time.monotonic())
        self.publish_state(applied)
        return self.loop.diverged()

    def close(self, ack_timeout_s: float = 3.0) -> None:
        if self.realtime is not None:   # a signal stopped the run: no tick publishes on a closing node
            self.realtime.stop_clock()
        if not self.done and self.supervisor.started and self.context.ok():
            self.publish_interrupted()
        super().close(ack_timeout_s)

    def publish_interrupted(self) -> None:
        """The final status of a run a stop signal cut short: the steps it made and the wall time it had, so
        that its report says it was interrupted (no end-of-run line: the run did not end by itself)."""
        t = self.loop.k * self.cfg["Ts"]
        values = self.loop.final_values(EXIT_INTERRUPTED, self.supervisor.wall_s(time.monotonic()),
                                        self.malformed_counts(), {})
        message = f"interrupted at t={t:.6f} s by a stop signal"
        self.diag_pub.publish(diagnostic_array("sim", "arm_sim", ERROR, message, self.loop.t_ns, values))
        self.get_logger().info(message)

    def exit_code_when_stopped(self) -> int:
        return self.exit_code if self.done else 130   # stopped before the run ended: it did not complete

    def finish(self, code: int, message: str):
        if self.done:   # once: composed, the timers keep firing while the recorder drains
            return
        realtime = {} if self.realtime is None else self.realtime.finish()
        values = self.loop.final_values(code, self.supervisor.wall_s(time.monotonic()), self.malformed_counts(),
                                        realtime)
        level = OK if code == 0 else ERROR
        self.diag_pub.publish(diagnostic_array("sim", "arm_sim", level, message, self.loop.t_ns, values))
        (self.get_logger().info if code == 0 else self.get_logger().error)(
            f"{message}; " + ", ".join(f"{k}={v}" for k, v in values.items()))
        print(f"{sv.END_OF_RUN} {code}", flush=True)   # the launcher reads this line: shutdown begins
        self.exit_code, self.done = code, True


main = main_for(SimNode)
