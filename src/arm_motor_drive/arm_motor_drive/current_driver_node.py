"""`current_driver`: composes feedback (+ feedforward) of each step and sends the result to the sim.

zoh → /arm/motor_current (JointState, effort = current [A]); policy → /arm/motor_command (the labelled law
of `arm_common.messages`). Rejections, saturation and slew limiting are counted on /diagnostics.

mode=electrical|switching (zoh only): the composed current is the reference of a PI current loop driving
each armature through the chopper (`arm_motor_drive.electrical`), with the motor velocity of the step's
state; the sim gets the armature's mean current over the period, and /arm/drive carries, per motor,
``i_ref/ i_mean/ i_end/ v_mean/ v_saturated_s/ energy_j/ copper_j`` (labelled entries, values in effort).
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import JointState

import time

import numpy as np
import rclpy

from arm_common import cdr, messages
from arm_common.lockstep import StampJoin
from arm_common.motor_law import MotorLaw
from arm_common.node_runtime import RUN_QOS, LockstepNode, NodeStartError, declare_parameters, main_for, set_stamp
from arm_motor_drive.driver import driver_from_config, motor_names
from arm_motor_drive.electrical import PERIOD_QUANTITIES, ElectricalDrive, drive_from_config
from arm_motor_drive.parameters import DRIVER_PARAMETERS


class CurrentDriverNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("current_driver", **node_options)
        c = self.cfg = declare_parameters(self, DRIVER_PARAMETERS)
        self.joints = tuple(n for n in c["joints"].split(",") if n)
        self.motors = motor_names(c)
        self.driver = driver_from_config(c)
        # The state gates a step: inputs stamped for a step the simulator has not announced wait for it.
        self.join = StampJoin(("state", "feedback", "feedforward") if c["use_feedforward"] else ("state", "feedback"))
        topic = "/arm/motor_command" if c["command"] == "policy" else "/arm/motor_current"
        self.pub = self.create_publisher(JointState, topic, RUN_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", RUN_QOS)
        self.drive = self.electrical_drive(c)
        if self.drive is not None:
            self.drive_pub = self.create_publisher(JointState, "/arm/drive", RUN_QOS)
            self.drive_names = [f"{q}/{m}" for q in PERIOD_QUANTITIES for m in self.motors]
        self.inputs = {"feedback": "/arm/current/feedback", "feedforward": "/arm/current/feedforward"}
        for name in (n for n in self.join.required if n != "state"):
            self.subscribe_joint_states(self.inputs[name], lambda m, n=name: self.offer(n, m))
        self.steps = 0
        self.reported_rejections = 0
        # Watchdog: the oldest unanswered state starts the clock (a newer one, in real time, must not restart
        # it); once it fires, every later state gets the flagged safe command at once (a latched fault).
        self.waiting: tuple[int, float] | None = None
        self.latest_state: tuple[int, float] | None = None
        self.tripped: list[str] | None = None
        # An ideal drive needs only the state's stamp; an electrical one the motor velocity too.
        if self.drive is None:
            self._subscribe_raw(JointState, "/joint_states", cdr.stamp_of, lambda t: self.on_state(t, None), RUN_QOS)
        else:
            self.subscribe_joint_states("/joint_states", lambda m: self.on_state(m.stamp_ns, m))
        self.create_timer(min(0.05, c["watchdog_s"] / 4), self.on_watchdog)

    def electrical_drive(self, c) -> ElectricalDrive | None:
        if c["mode"] != "ideal" and c["command"] != "zoh":
            raise NodeStartError(f"current_driver: parameter 'mode' = {c['mode']!r} is invalid with command="
                                 f"{c['command']!r}: allowed 'ideal' (the electrical drive samples at the PWM rate; "
                                 "a policy law is executed continuously by the simulator)")
        try:
            return drive_from_config(c, len(self.motors))
        except ValueError as err:
            raise NodeStartError(f"current_driver: {err}") from err

    def on_state(self, stamp: int, msg: cdr.JointStateData | None):
        try:
            omega = None if msg is None else messages.state_vector(msg, self.motors)[1::2]
        except KeyError as err:
            self.driver.counters.add("malformed")
            self.get_logger().error(f"malformed state at stamp {stamp}: missing {err}")
            omega = np.full(len(self.motors), np.nan)
        fresh = self.join.last_answered is None or stamp > self.join.last_answered
        if fresh:
            if self.latest_state is None or stamp > self.latest_state[0]:
                self.latest_state = (stamp, time.monotonic())
            if self.waiting is None:   # a re-sent state keeps its clock
                self.waiting = self.latest_state
            if self.tripped is not None:
                self.send_safe(stamp, omega)
                return
        self.offer("state", None, stamp, omega)

    def on_watchdog(self):
        # Armed after the first completed step: before it, a silent input is DDS still matching, not a fault.
        if self.waiting is None or self.join.last_answered is None:
            return
        oldest, since = self.waiting
        if self.join.last_answered >= oldest:
            self.waiting = None
            return
        if self.tripped is not None or time.monotonic() - since < self.cfg["watchdog_s"]:
            return
        # The newest state's step: in lockstep the same one; in real time the one the sim is on.
        stamp = self.latest_state[0]
        have = self.join.pending.get(stamp, {})
        silent = [name for name in self.join.required if name not in have]
        self.tripped = sorted({info.node_name for name in silent
                               for info in self.get_publishers_info_by_topic(self.inputs[name])}) or silent
        text = (f"watchdog: no {', '.join(silent)} for t={oldest * 1e-9:.6f} s within {self.cfg['watchdog_s']} s "
                f"(silent: {', '.join(self.tripped)}); safe command sent from t={stamp * 1e-9:.6f} s")
        self.get_logger().error(text)
        self.send_safe(stamp, have.get("state"))
        self.waiting = None
        self.publish_diagnostics(stamp, DiagnosticStatus.ERROR, text)

    def send_safe(self, stamp, omega):
        """The safe command for a step, flagged so that the simulator applies it and ends the run naming the
        silent nodes."""
        law = self.through_drive(stamp, self.driver.watchdog_law(self.cfg["watchdog_command"]), omega)
        self.driver.counters.add("watchdog")
        out = self.command_message(stamp, law, flags=[f"watchdog/{n}" for n in self.tripped])
        self.join.answered(stamp, out)
        self.pub.publish(out)

    def through_drive(self, stamp, law: MotorLaw, omega) -> MotorLaw:
        """What reaches the motors: the law itself (ideal), or the armature's mean current over the step."""
        if self.drive is None:
            return law
        r = self.drive.run(law.current, np.zeros(len(self.motors)) if omega is None else omega)
        values = np.concatenate([getattr(r, q) for q in PERIOD_QUANTITIES])
        self.drive_pub.publish(messages.joint_state(stamp, self.drive_names, effort=values))
        if np.any(r.v_saturated_s > 0):
            self.driver.counters.add("voltage_saturated_steps")
        return MotorLaw(current=r.i_mean, current_limit=law.current_limit)

    def command_message(self, stamp, law: MotorLaw, flags=()) -> bytes:
        """The command to the sim: the labelled law (policy) or the currents (zoh), and any flag entries."""
        if self.cfg["command"] == "policy":
            return messages.law_message(stamp, self.joints, self.motors, law, flags)
        effort = np.concatenate([law.current, np.zeros(len(flags))])
        return messages.joint_state(stamp, self.motors + tuple(flags), effort=effort)

    def decode(self, name, msg):
        if name == "feedforward":
            return messages.currents(msg, self.motors)
        if self.cfg["command"] == "policy":
            return messages.law_from_message(msg, self.joints, self.motors)
        return MotorLaw(current=messages.currents(msg, self.motors))

    def offer(self, name, msg, stamp=None, state_value=None):
        stamp = msg.stamp_ns if stamp is None else stamp
        try:
            value = state_value if name == "state" else self.decode(name, msg)
        except (KeyError, IndexError) as err:
            self.driver.counters.add("malformed")
            self.get_logger().error(f"malformed {name} message at stamp {stamp}: missing {err}")
            value = MotorLaw(current=[float("nan")] * len(self.motors)) if name == "feedback" else \
                [float("nan")] * len(self.motors)
        status, cached = self.join.add(name, stamp, value)
        if status == "duplicate" and name == "state":
            self.pub.publish(cached)
        if status != "complete":
            return
        law = self.driver.compose(cached["feedback"], cached.get("feedforward"), self.cfg["Ts"])
        out = self.command_message(stamp, self.through_drive(stamp, law, cached["state"]))
        self.join.answered(stamp, out)
        self.pub.publish(out)
        self.steps += 1
        if self.waiting is not None and stamp >= self.waiting[0]:   # a newer state already waiting keeps its time
            self.waiting = self.latest_state if self.latest_state[0] > stamp else None
        rejected = self.driver.counters["rejected"]
        if rejected != self.reported_rejections or self.steps % self.cfg["diagnostics_every"] == 0:
            level = DiagnosticStatus.WARN if rejected != self.reported_rejections else DiagnosticStatus.OK
            text = self.driver.last_reject_reason if level == DiagnosticStatus.WARN else "ok"
            if level == DiagnosticStatus.WARN:
                self.get_logger().warning(f"rejected command at stamp {stamp}: {text}")
            self.reported_rejections = rejected
            self.publish_diagnostics(stamp, level, text)

    def publish_diagnostics(self, stamp, level, text):
        arr = DiagnosticArray()
        set_stamp(arr.header, stamp)
        values = {"steps": self.steps, **self.driver.counters.values, **self.join.counters.values,
                  **self.malformed_counts()}
        status = DiagnosticStatus(level=level, name="current_driver", message=text, hardware_id="arm_motor_drive")
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        arr.status = [status]
        self.diag_pub.publish(arr)

    def close(self, ack_timeout_s: float = 3.0):
        if self.steps and rclpy.ok():
            self.publish_diagnostics(self.join.last_answered or 0, DiagnosticStatus.OK, "final counts")
        super().close(ack_timeout_s)


main = main_for(CurrentDriverNode)
