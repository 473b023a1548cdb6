"""`rpp_reference`: the step reference of every rpp joint on /arm/reference, one step ahead of /clock.

From t = 0 on, every joint's reference position is `step`, at rest (zero velocity and acceleration): the
source's step, applied at the first sample. As flex2's `reference` does, when /clock announces t_k the node sends
the reference of t_{k+1} (and at the first step that of t_k too), which takes this hop off the lockstep's critical
path; stamps pair it with its state, never arrival.
"""
from __future__ import annotations

import numpy as np
from trajectory_msgs.msg import JointTrajectory

from arm_common import messages
from arm_common.node_runtime import RUN_QOS, ReferenceAheadNode, declare_parameters, main_for
from arm_rpp.control_parameters import RPP_REFERENCE_PARAMETERS
from arm_rpp.model import JOINT_NAMES


class RppReferenceNode(ReferenceAheadNode):
    def __init__(self, **node_options):
        super().__init__("rpp_reference", **node_options)
        self.cfg = declare_parameters(self, RPP_REFERENCE_PARAMETERS)
        # (position, velocity) per joint, and its rate: a constant reference.
        self.x_ref = np.tile([self.cfg["step"], 0.0], len(JOINT_NAMES))
        self.rate = np.zeros_like(self.x_ref)
        self.pub = self.create_publisher(JointTrajectory, "/arm/reference", RUN_QOS)
        self.start_reference(self.cfg["Ts"])

    def publish_reference(self, t_ns: int):
        self.pub.publish(messages.reference_message(t_ns, JOINT_NAMES, self.x_ref, self.rate))


main = main_for(RppReferenceNode)
