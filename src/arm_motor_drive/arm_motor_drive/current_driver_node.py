"""`current_driver`: composes feedback (+ feedforward) of each step and sends the result to the sim.

zoh → /arm/motor_current (JointState, effort = current [A]); policy → /arm/motor_command (the labelled law
of `arm_common.messages`). Rejections, saturation and slew limiting are counted on /diagnostics.
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import JointState

import rclpy

from arm_common import messages
from arm_common.lockstep import StampJoin
from arm_common.motor_law import MotorLaw
from arm_common.node_runtime import RUN_QOS, LockstepNode, declare_parameters, main_for, set_stamp, stamp_ns
from arm_motor_drive.driver import CurrentDriver, DriverConfig
from arm_motor_drive.parameters import DRIVER_PARAMETERS


class CurrentDriverNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("current_driver", **node_options)
        c = self.cfg = declare_parameters(self, DRIVER_PARAMETERS)
        self.joints = tuple(n for n in c["joints"].split(",") if n)
        self.motors = tuple(n for n in c["motors"].split(",") if n)
        self.driver = CurrentDriver(DriverConfig(n_motors=len(self.motors), current_limit=c["current_limit"],
                                                 slew_rate=c["slew_rate"], reject_above=c["reject_above"],
                                                 on_reject=c["on_reject"]))
        self.join = StampJoin(("feedback", "feedforward") if c["use_feedforward"] else ("feedback",))
        topic = "/arm/motor_command" if c["command"] == "policy" else "/arm/motor_current"
        self.pub = self.create_publisher(JointState, topic, RUN_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", RUN_QOS)
        self.create_subscription(JointState, "/arm/current/feedback",
                                 lambda m: self.offer("feedback", m), RUN_QOS)
        if c["use_feedforward"]:
            self.create_subscription(JointState, "/arm/current/feedforward",
                                     lambda m: self.offer("feedforward", m), RUN_QOS)
        self.steps = 0
        self.reported_rejections = 0

    def decode(self, name, msg):
        if name == "feedforward":
            return messages.currents(msg, self.motors)
        if self.cfg["command"] == "policy":
            return messages.law_from_message(msg, self.joints, self.motors)
        return MotorLaw(current=messages.currents(msg, self.motors))

    def offer(self, name, msg):
        stamp = stamp_ns(msg)
        try:
            value = self.decode(name, msg)
        except (KeyError, IndexError) as err:
            self.driver.counters.add("malformed")
            self.get_logger().error(f"malformed {name} message at stamp {stamp}: missing {err}")
            value = MotorLaw(current=[float("nan")] * len(self.motors)) if name == "feedback" else \
                [float("nan")] * len(self.motors)
        status, cached = self.join.add(name, stamp, value)
        if status == "duplicate" and name == "feedback":
            self.pub.publish(cached)
        if status != "complete":
            return
        law = self.driver.compose(cached["feedback"], cached.get("feedforward"), self.cfg["Ts"])
        if self.cfg["command"] == "policy":
            out = messages.law_message(stamp, self.joints, self.motors, law)
        else:
            out = messages.joint_state(stamp, self.motors, effort=law.current)
        self.join.answered(stamp, out)
        self.pub.publish(out)
        self.steps += 1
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
        values = {"steps": self.steps, **self.driver.counters.values, **self.join.counters.values}
        status = DiagnosticStatus(level=level, name="current_driver", message=text, hardware_id="arm_motor_drive")
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        arr.status = [status]
        self.diag_pub.publish(arr)

    def close(self, ack_timeout_s: float = 3.0):
        if self.steps and rclpy.ok():
            self.publish_diagnostics(self.join.last_answered or 0, DiagnosticStatus.OK, "final counts")
        super().close(ack_timeout_s)


main = main_for(CurrentDriverNode)
