"""`rrr_reference`: the resolved joint trajectory of the square task, one sample per /clock step.

At start it plans the trajectory from its parameters (`arm_rrr.planning.planner.plan`: the same call the
offline planner makes, so the samples are the planner's bit for bit). Each /clock t_k is answered on
/arm/reference with sample k: positions, velocities, accelerations = q, q̇, q̈ and effort = the planned
inverse-dynamics torque τ_k [N·m].
"""
from __future__ import annotations

import numpy as np
from trajectory_msgs.msg import JointTrajectory

from arm_common import messages
from arm_common.node_runtime import RUN_QOS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_rrr.control_parameters import RRR_REFERENCE_PARAMETERS
from arm_rrr.planning.planner import trajectory_from_config
from arm_rrr.parameters import JOINT_NAMES


class RrrReferenceNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("rrr_reference", **node_options)
        c = self.cfg = declare_parameters(self, RRR_REFERENCE_PARAMETERS)
        try:
            self.trajectory = trajectory_from_config(c)
        except ValueError as err:  # an unreachable start or a duration off the grid
            raise NodeStartError(f"rrr_reference: {err}") from err
        if not np.all(np.isfinite(self.trajectory.tau)):
            raise NodeStartError("rrr_reference: the planned trajectory is not finite (the orientation path "
                                 "leaves the workspace or meets a singularity)")
        tr = self.trajectory
        self.get_logger().info(f"method={c['method']} mass_matrix={c['mass_matrix']} k={c['k']:.6g} "
                               f"alpha_1a={c['alpha_1a']:.6g} rad: E={tr.E:.4f} N m, tau_max={tr.tau_max.round(3)}")
        self.pub = self.create_publisher(JointTrajectory, "/arm/reference", RUN_QOS)
        self.subscribe_clock(self.on_clock)

    def on_clock(self, t_ns: int):
        tr = self.trajectory
        i = tr.index_at(t_ns * 1e-9)
        x_ref, rate = np.empty(6), np.empty(6)
        x_ref[0::2], x_ref[1::2] = tr.q[i], tr.qd[i]
        rate[0::2], rate[1::2] = tr.qd[i], tr.qdd[i]
        self.pub.publish(messages.reference_message(t_ns, JOINT_NAMES, x_ref, rate, effort=tr.tau[i]))


main = main_for(RrrReferenceNode)
