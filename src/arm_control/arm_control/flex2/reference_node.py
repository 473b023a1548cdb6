"""`reference`: publishes the flex2 reference on /arm/reference, one step ahead of /clock
(`ReferenceAheadNode`). Stamps pair it with its state, never arrival."""
from __future__ import annotations

from trajectory_msgs.msg import JointTrajectory

from arm_common import messages
from arm_common.node_runtime import RUN_QOS, ReferenceAheadNode, declare_parameters, main_for
from arm_control.flex2.parameters import REFERENCE_PARAMETERS
from arm_control.flex2.references import reference
from arm_models.flex2.model import JOINT_NAMES


class ReferenceNode(ReferenceAheadNode):
    def __init__(self, **node_options):
        super().__init__("reference", **node_options)
        self.cfg = declare_parameters(self, REFERENCE_PARAMETERS)
        self.pub = self.create_publisher(JointTrajectory, "/arm/reference", RUN_QOS)
        self.start_reference(self.cfg["Ts"])

    def publish_reference(self, t_ns: int):
        self.step_boundary(t_ns)   # a live set point holds from the first reference sent after it
        x_ref, rate = reference(self.cfg["reference"], t_ns * 1e-9, self.cfg["set_point"])
        self.pub.publish(messages.reference_message(t_ns, JOINT_NAMES, x_ref, rate))


main = main_for(ReferenceNode)
