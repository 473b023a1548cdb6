"""`feedforward`: answers each /arm/reference with the gravity feedforward current of the same stamp."""
from __future__ import annotations

from sensor_msgs.msg import JointState

from arm_common import messages
from arm_common.node_runtime import RUN_QOS, LockstepNode, declare_parameters, main_for
from arm_control.flex2.feedforward import feedforward_current
from arm_control.flex2.parameters import FEEDFORWARD_PARAMETERS
from arm_models.flex2.model import JOINT_NAMES, MOTOR_NAMES, Flex2Params


class FeedforwardNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("feedforward", **node_options)
        self.cfg = declare_parameters(self, FEEDFORWARD_PARAMETERS)
        self.params = Flex2Params.from_config(self.cfg)
        self.pub = self.create_publisher(JointState, "/arm/current/feedforward", RUN_QOS)
        self.subscribe_trajectory("/arm/reference", self.on_reference)

    def on_reference(self, msg):
        x_ref, _ = messages.reference_vectors(msg, JOINT_NAMES)
        current = feedforward_current(self.params, self.cfg["feedforward"], x_ref)
        self.pub.publish(messages.joint_state(msg.stamp_ns, MOTOR_NAMES, effort=current))


main = main_for(FeedforwardNode)
