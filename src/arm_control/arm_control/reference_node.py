"""`reference`: publishes the arm's reference on /arm/reference, one step ahead of /clock
(`ReferenceAheadNode`; the trajectory itself: `ControlDesign.reference`). Stamps pair it with its state,
never arrival."""
from __future__ import annotations

from trajectory_msgs.msg import JointTrajectory

from arm_common import messages, system
from arm_common.node_runtime import RUN_QOS, NodeStartError, ReferenceAheadNode, declare_parameters, main_for
from arm_control.control_design import chosen_system, design_of, node_schema


class ReferenceNode(ReferenceAheadNode):
    def __init__(self, **node_options):
        super().__init__("reference", **node_options)
        name = chosen_system(self._parameter_overrides)
        try:
            self.design = design_of(name)
            self.cfg = declare_parameters(self, node_schema(name, "reference"))
        except (system.UnknownSystem, LookupError) as err:
            raise NodeStartError(f"reference: parameter 'system' = {name!r} is invalid: {err}") from err
        self.joints, _ = self.design.names(self.cfg)
        self.pub = self.create_publisher(JointTrajectory, "/arm/reference", RUN_QOS)
        self.start_reference(self.cfg["Ts"])

    def publish_reference(self, t_ns: int):
        self.step_boundary(t_ns)   # a live set point holds from the first reference sent after it
        x_ref, rate = self.design.reference(self.cfg, t_ns * 1e-9)
        self.pub.publish(messages.reference_message(t_ns, self.joints, x_ref, rate))


main = main_for(ReferenceNode)
