"""`reference`: publishes the reference of each step on /arm/reference when /clock announces the step."""
from __future__ import annotations

from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import JointTrajectory

from arm_common import messages
from arm_common.node_runtime import RUN_QOS, LockstepNode, declare_parameters, main_for
from arm_control.parameters import REFERENCE_PARAMETERS
from arm_control.references import reference
from arm_sim.flex2_model import JOINT_NAMES


class ReferenceNode(LockstepNode):
    def __init__(self):
        super().__init__("reference")
        self.cfg = declare_parameters(self, REFERENCE_PARAMETERS)
        self.pub = self.create_publisher(JointTrajectory, "/arm/reference", RUN_QOS)
        self.create_subscription(Clock, "/clock", self.on_clock, RUN_QOS)

    def on_clock(self, msg: Clock):
        t_ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        x_ref, rate = reference(self.cfg["reference"], t_ns * 1e-9)
        self.pub.publish(messages.reference_message(t_ns, JOINT_NAMES, x_ref, rate))


main = main_for(ReferenceNode)
