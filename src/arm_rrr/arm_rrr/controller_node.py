"""`rrr_controller`: computed torque + PD, answering each /joint_states with the currents of the same stamp.

State and reference of t_k are paired by stamp (`answer_state_and_reference`); the torque
τ = M(q)(q̈_ref + K_d ė + K_p e) + c + g (`ComputedTorquePD`, the controller's model being the rigid arm) goes
out on /arm/current/feedback as the motor currents i = τ / k_t (JointState over the motors, effort [A]).
A re-sent state is answered from the cache.
"""
from __future__ import annotations

import numpy as np
from sensor_msgs.msg import JointState

from arm_common import messages
from arm_common.node_runtime import RUN_QOS, LockstepNode, declare_parameters, main_for
from arm_rrr.computed_torque import controller_from_config
from arm_rrr.control_parameters import RRR_CONTROLLER_PARAMETERS
from arm_rrr.parameters import JOINT_NAMES, MOTOR_NAMES


def split(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities of a (position, velocity)-per-joint vector, as contiguous arrays: the offline twin
    computes on contiguous rows, and numpy's vector loops may round differently on strided input."""
    return np.ascontiguousarray(x[0::2]), np.ascontiguousarray(x[1::2])


class RrrControllerNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("rrr_controller", **node_options)
        c = self.cfg = declare_parameters(self, RRR_CONTROLLER_PARAMETERS)
        self.law = controller_from_config(c)
        self.k_t = c["k_t"]
        self.get_logger().info(f"computed torque + PD: kp={self.law.kp[0]:.6g}, kd={self.law.kd[0]:.6g}, "
                               f"k_t={self.k_t:g} N m/A")
        self.pub = self.create_publisher(JointState, "/arm/current/feedback", RUN_QOS)
        self.answer_state_and_reference(self.respond, self.pub.publish)

    def respond(self, stamp, value):
        q, qd = split(messages.state_vector(value["state"], JOINT_NAMES))
        x_ref, rate = messages.reference_vectors(value["reference"], JOINT_NAMES)
        q_ref, qd_ref = split(x_ref)
        _, qdd_ref = split(rate)
        tau = self.law.torque(q, qd, q_ref, qd_ref, qdd_ref)
        return messages.joint_state(stamp, MOTOR_NAMES, effort=tau / self.k_t)


main = main_for(RrrControllerNode)
