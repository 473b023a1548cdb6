"""A user's own flex2 feedback node in one file: a plain PD on the two link angles (docs/adding-a-controller.md).

    i_m = KP (θ̃_link_m − θ_link_m) + KD (dθ̃_link_m/dt − θ̇_link_m)        for motor m = 1, 2  [A]

It answers each /joint_states, paired by stamp with /arm/reference, on /arm/current/feedback, the topic of the
lqr_pid node it replaces. With `command=zoh` it sends the current of the step; with `command=policy` it sends the
same PD as a law (gain, reference and its rate) that the sim executes over the step. Gravity is left to the
stack's feedforward node (`controller=pd_ff`).
"""
import numpy as np
from sensor_msgs.msg import JointState

from arm_common import messages
from arm_common.motor_law import MotorLaw
from arm_common.node_runtime import RUN_QOS, LockstepNode, declare_parameters, main_for
from arm_control.control_design import node_schema
from arm_flex2.model import JOINT_NAMES, MOTOR_NAMES

KP = 20.0   # A/rad
KD = 2.0    # A·s/rad
LINKS = (0, 2)   # the link angles in flex2's state x = (θ1, θ̇1, θ2, θ̇2, θm1, θ̇m1, θm2, θ̇m2)


def pd_gain() -> np.ndarray:
    """The PD as a state feedback i = G (x̃ − x): row m acts on link m's angle and rate."""
    G = np.zeros((len(MOTOR_NAMES), 2 * len(JOINT_NAMES)))
    for m, column in enumerate(LINKS):
        G[m, column], G[m, column + 1] = KP, KD
    return G


class LinkPdNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("link_pd", **node_options)   # the stack starts it under lqr_pid's name
        # The stack hands this node lqr_pid's parameters for flex2; declare them all (command is the one used).
        self.cfg = declare_parameters(self, node_schema("flex2", "feedback"))
        self.gain = pd_gain()
        self.pub = self.create_publisher(JointState, "/arm/current/feedback", RUN_QOS)
        self.answer_state_and_reference(self.respond, self.pub.publish)

    def respond(self, stamp, inputs):
        x = messages.state_vector(inputs["state"], JOINT_NAMES)
        x_ref, rate = messages.reference_vectors(inputs["reference"], JOINT_NAMES)
        if self.cfg["command"] == "policy":
            law = MotorLaw(current=np.zeros(len(MOTOR_NAMES)), gain=self.gain, reference=x_ref, reference_rate=rate)
            return messages.law_message(stamp, JOINT_NAMES, MOTOR_NAMES, law)
        return messages.joint_state(stamp, MOTOR_NAMES, effort=self.gain @ (x_ref - x))


main = main_for(LinkPdNode)

if __name__ == "__main__":
    main()
