"""`feedforward`: answers each /arm/reference with the arm's feedforward current of the same stamp
(flex2: the gravity feedforward; `ControlDesign.feedforward`)."""
from __future__ import annotations

from sensor_msgs.msg import JointState

from arm_common import messages, system
from arm_common.node_runtime import RUN_QOS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_control.control_design import chosen_system, design_of, node_schema


class FeedforwardNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("feedforward", **node_options)
        name = chosen_system(self._parameter_overrides)
        try:
            design = design_of(name)
            self.cfg = declare_parameters(self, node_schema(name, "feedforward"))
        except (system.UnknownSystem, LookupError) as err:
            raise NodeStartError(f"feedforward: parameter 'system' = {name!r} is invalid: {err}") from err
        self.joints, self.motors = design.names(self.cfg)
        self.current_of = design.feedforward(self.cfg)
        self.pub = self.create_publisher(JointState, "/arm/current/feedforward", RUN_QOS)
        self.subscribe_trajectory("/arm/reference", self.on_reference)

    def on_reference(self, msg):
        x_ref, _ = messages.reference_vectors(msg, self.joints)
        self.pub.publish(messages.joint_state(msg.stamp_ns, self.motors, effort=self.current_of(x_ref)))


main = main_for(FeedforwardNode)
