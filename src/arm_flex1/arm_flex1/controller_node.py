"""`flex1_controller`: answers each /joint_states with the current of the same stamp on /arm/current/feedback.

The set point is a parameter, so the state alone completes a step (no /arm/reference). The LQR is designed
at start (`arm_flex1.controller.controller_from_config`) and its design (K, Q, R, x*, i*, poles) is published
latched on /arm/controller_design, so it travels inside the recording. A re-sent state gets the cached answer.
"""
from __future__ import annotations


from sensor_msgs.msg import JointState
from std_msgs.msg import String

from arm_common import messages, strict_json
from arm_common.lockstep import StepResponder
from arm_common.node_runtime import LATCHED_QOS, RUN_QOS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_flex1.controller import FLEX1_CONTROLLER_PARAMETERS, controller_from_config
from arm_flex1.model import JOINT_NAMES, MOTOR_NAMES


class Flex1ControllerNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("flex1_controller", **node_options)
        c = self.cfg = declare_parameters(self, FLEX1_CONTROLLER_PARAMETERS)
        try:
            self.law, design = controller_from_config(c)
        except ValueError as err:
            raise NodeStartError(f"flex1_controller: parameters 'Q' = {c['Q']}, 'R' = {c['R']}: {err}") from err
        self.pub = self.create_publisher(JointState, "/arm/current/feedback", RUN_QOS)
        self.design_pub = self.create_publisher(String, "/arm/controller_design", LATCHED_QOS)
        self.design_pub.publish(String(data=strict_json.dumps(design)))
        self.get_logger().info(f"LQR about q1* = {c['setpoint']:g} rad: K = {self.law.K.round(4).tolist()}, "
                               f"i* = {self.law.i_star:.4g} A")
        responder = StepResponder(("state",), self.respond, self.pub.publish)
        self.subscribe_joint_states("/joint_states", lambda m: responder.offer("state", m.stamp_ns, m))

    def respond(self, stamp, inputs):
        x = messages.state_vector(inputs["state"], JOINT_NAMES)
        return messages.joint_state(stamp, MOTOR_NAMES, effort=[self.law.current(x)])


main = main_for(Flex1ControllerNode)
