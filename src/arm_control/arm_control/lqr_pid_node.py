"""`lqr_pid`: answers each /joint_states with the feedback of the same stamp on /arm/current/feedback.

zoh: the PD (+ integral) current to hold over the step; policy: the law (gain, reference and its rate,
held integral current) for the drive to execute over the step. The arm (`system`, flex2 by default) designs
the gain at start (`ControlDesign.feedback`); the design is logged and published, latched, on
/arm/controller_design, so the recording holds it.
"""
from __future__ import annotations


from sensor_msgs.msg import JointState
from std_msgs.msg import String

from arm_common import messages, strict_json, system
from arm_common.node_runtime import LATCHED_QOS, RUN_QOS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_control.control_design import chosen_system, design_of, node_schema


class LqrPidNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("lqr_pid", **node_options)
        name = chosen_system(self._parameter_overrides)
        try:
            self.design = design_of(name)
            c = self.cfg = declare_parameters(self, node_schema(name, "feedback"))
        except (system.UnknownSystem, LookupError) as err:
            raise NodeStartError(f"lqr_pid: parameter 'system' = {name!r} is invalid: {err}") from err
        try:
            self.law, record = self.design.feedback(c)
        except ValueError as err:   # gains and integral action that do not fit (the design says why)
            raise NodeStartError(f"lqr_pid: {err}") from err
        self.joints, self.motors = self.design.names(c)
        self.pub = self.create_publisher(JointState, "/arm/current/feedback", RUN_QOS)
        # The design travels with the run: latched, so the recorder stores it whenever it joins.
        self.design_pub = self.create_publisher(String, "/arm/controller_design", LATCHED_QOS)
        self.design_pub.publish(String(data=strict_json.dumps(record)))
        self.get_logger().info(f"system={name} design: {record.get('law', 'lqr_pid')}")
        self.answer_state_and_reference(self.respond, self.pub.publish)

    def check_parameters(self, cfg: dict) -> None:
        """A live change must be one the design allows and must still give a gain."""
        self.design.check_feedback_change(self.cfg, cfg)
        try:
            self.design.feedback(cfg)
        except Exception as err:   # refused now, rather than failing at the step it would take effect
            raise ValueError(f"these weights give no gain: {err}") from err

    def apply_parameters(self, changes: dict) -> None:
        """The re-designed K from this step on; the integral state is kept (no bump in K_i z)."""
        law, record = self.design.feedback(self.cfg)
        law.z = self.law.z
        self.law = law
        self.design_pub.publish(String(data=strict_json.dumps(record)))
        self.get_logger().info(f"re-designed after the live change of {', '.join(sorted(changes))}")

    def respond(self, stamp, value):
        self.step_boundary(stamp)
        x = messages.state_vector(value["state"], self.joints)
        x_ref, rate = messages.reference_vectors(value["reference"], self.joints)
        if self.cfg["command"] == "policy":
            out = messages.law_message(stamp, self.joints, self.motors, self.law.law(x_ref, rate))
        else:
            out = messages.joint_state(stamp, self.motors, effort=self.law.current(x, x_ref, rate))
        self.law.integrate(x, x_ref, self.cfg["Ts"])
        return out


main = main_for(LqrPidNode)
