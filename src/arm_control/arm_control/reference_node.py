"""`reference`: publishes the flex2 reference on /arm/reference, one step ahead of /clock.

A trajectory is known in advance, so when /clock announces t_k the node sends the reference of t_{k+1}
(and, at the first step, of t_k too): the controllers hold it before the state of t_{k+1} arrives, which
takes the reference hop off the lockstep's critical path. Stamps pair it with its state, never arrival.
"""
from __future__ import annotations

from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import JointTrajectory

from arm_common import messages
from arm_common.node_runtime import RUN_QOS, LockstepNode, declare_parameters, main_for
from arm_control.parameters import REFERENCE_PARAMETERS
from arm_control.references import reference
from arm_sim.flex2_model import JOINT_NAMES


class ReferenceNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("reference", **node_options)
        self.cfg = declare_parameters(self, REFERENCE_PARAMETERS)
        self.pub = self.create_publisher(JointTrajectory, "/arm/reference", RUN_QOS)
        self.ts_ns = int(round(self.cfg["Ts"] * 1e9))
        self.sent_first = False
        self.create_subscription(Clock, "/clock", self.on_clock, RUN_QOS)

    def publish(self, t_ns: int):
        x_ref, rate = reference(self.cfg["reference"], t_ns * 1e-9)
        self.pub.publish(messages.reference_message(t_ns, JOINT_NAMES, x_ref, rate))

    def on_clock(self, msg: Clock):
        t_ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        if not self.sent_first:
            self.publish(t_ns)
            self.sent_first = True
        self.publish(t_ns + self.ts_ns)


main = main_for(ReferenceNode)
