"""`current_driver`: an rclpy adapter. Each step's feedback (+ feedforward), paired with its state by stamp,
becomes the command to the sim (zoh: /arm/motor_current; policy: /arm/motor_command) through
`arm_motor_drive.step` (law, rejections, limits, the electrical drive and /arm/drive); a silent input:
`arm_motor_drive.watchdog`. Counts on /diagnostics."""
from __future__ import annotations

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState

from arm_common import cdr, messages, motor_command
from arm_common.diagnostics import ERROR, OK, WARN, diagnostic_array
from arm_common.lockstep import StampJoin
from arm_common.motor_law import MotorLaw
from arm_common.node_runtime import RUN_QOS, STATUS_QOS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_motor_drive.motors import motor_names
from arm_motor_drive.parameters import DRIVER_PARAMETERS
from arm_motor_drive.step import INPUT_TOPICS, DriverStep, drive_names
from arm_motor_drive.watchdog import Watchdog


class CurrentDriverNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("current_driver", **node_options)
        c = self.cfg = declare_parameters(self, DRIVER_PARAMETERS)
        self.joints, self.motors = tuple(n for n in c["joints"].split(",") if n), motor_names(c)
        self.policy = c["command"] == "policy"
        try:
            self.driver = DriverStep.from_config(c)
        except ValueError as err:
            raise NodeStartError(f"current_driver: {err}") from err
        self.join = StampJoin(("state", "feedback", "feedforward") if c["use_feedforward"] else ("state", "feedback"))
        self.pub = self.create_publisher(JointState, motor_command.command_topic(c["command"]), RUN_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", STATUS_QOS)
        self.drive_pub = None if self.driver.drive is None else self.create_publisher(JointState, "/arm/drive", RUN_QOS)
        self.drive_names = drive_names(self.motors)
        for name in (n for n in self.join.required if n != "state"):
            self.subscribe_joint_states(INPUT_TOPICS[name], lambda m, n=name: self.offer(n, m.stamp_ns,
                                                                                         self.decode(n, m)))
        self.watchdog = Watchdog(c["watchdog_s"])
        if self.driver.drive is None:   # an ideal drive needs only the state's stamp, an electrical one its velocity
            self._subscribe_raw(JointState, "/joint_states", cdr.stamp_of, lambda t: self.on_state(t, None), RUN_QOS)
        else:
            self.subscribe_joint_states("/joint_states", lambda m: self.on_state(m.stamp_ns, m))
        self.create_timer(min(0.05, c["watchdog_s"] / 4), self.on_watchdog)

    def on_state(self, stamp: int, msg: cdr.JointStateData | None):
        speeds = self.driver.speeds
        try:
            omega = None if msg is None else speeds.of(messages.state_vector(msg, speeds.joints)[1::2])
        except KeyError as err:
            self.driver.counters.add("malformed")
            self.get_logger().error(f"malformed state at stamp {stamp}: missing {err}")
            omega = np.full(len(self.motors), np.nan)
        if self.watchdog.state_arrived(stamp, time.monotonic(), self.join.last_answered):
            self.publish_step(stamp, *self.driver.safe(self.cfg["watchdog_command"], omega),
                              flags=motor_command.watchdog_flags(self.watchdog.tripped))
        else:
            self.offer("state", stamp, omega)

    def on_watchdog(self):
        if (stamp := self.watchdog.due(time.monotonic(), self.join.last_answered)) is None:
            return
        have = self.join.pending.get(stamp, {})
        text = self.watchdog.trip(stamp, self.join.required, have, lambda name: (
            info.node_name for info in self.get_publishers_info_by_topic(INPUT_TOPICS[name])))
        self.get_logger().error(text)
        self.publish_step(stamp, *self.driver.safe(self.cfg["watchdog_command"], have.get("state")),
                          flags=motor_command.watchdog_flags(self.watchdog.tripped))
        self.publish_diagnostics(stamp, ERROR, text)

    def publish_step(self, stamp: int, law: MotorLaw, drive_values, flags=()) -> None:
        """Send a step's command (and its /arm/drive values first); it is the cached answer to a re-sent state."""
        if drive_values is not None:
            self.drive_pub.publish(messages.joint_state(stamp, self.drive_names, effort=drive_values))
        out = motor_command.command_message(stamp, self.policy, self.joints, self.motors, law, flags)
        self.join.answered(stamp, out)
        self.pub.publish(out)

    def decode(self, name: str, msg: cdr.JointStateData):
        """An input's value; a malformed one is counted, logged, and made NaN (the driver then rejects it)."""
        try:
            if name == "feedforward":
                return messages.currents(msg, self.motors)
            return motor_command.read_law(msg, self.policy, self.joints, self.motors)
        except (KeyError, IndexError) as err:
            self.driver.counters.add("malformed")
            self.get_logger().error(f"malformed {name} message at stamp {msg.stamp_ns}: missing {err}")
            return self.driver.malformed_input(name)

    def offer(self, name: str, stamp: int, value):
        """One input of a step (the state's value: its motor velocities, or None in ideal mode)."""
        status, got = self.join.add(name, stamp, value)
        if status == "duplicate" and name == "state":
            self.pub.publish(got)
        if status != "complete":
            return
        self.step_boundary(stamp)
        self.publish_step(stamp, *self.driver.compose(got["feedback"], got.get("feedforward"), got["state"]))
        self.watchdog.answered(stamp)
        if (due := self.driver.report_due(self.cfg["diagnostics_every"])) is not None:
            rejected, text = due
            if rejected:
                self.get_logger().warning(f"rejected command at stamp {stamp}: {text}")
            self.publish_diagnostics(stamp, WARN if rejected else OK, text)

    def apply_parameters(self, changes: dict) -> None:
        """Live limits and watchdog: the law's config and the watchdog read them from this step on."""
        config = self.driver.driver.config
        for name in ("current_limit", "slew_rate", "reject_above"):
            setattr(config, name, self.cfg[name])
        self.watchdog.timeout_s = self.cfg["watchdog_s"]

    def publish_diagnostics(self, stamp, level, text):
        values = {"steps": self.driver.steps, **self.driver.counters.values, **self.join.counters.values,
                  **self.malformed_counts()}
        self.diag_pub.publish(diagnostic_array("current_driver", "arm_motor_drive", level, text, stamp, values))

    def close(self, ack_timeout_s: float = 3.0):
        if self.driver.steps and self.context.ok():
            self.publish_diagnostics(self.join.last_answered or 0, OK, "final counts")
        super().close(ack_timeout_s)


main = main_for(CurrentDriverNode)
