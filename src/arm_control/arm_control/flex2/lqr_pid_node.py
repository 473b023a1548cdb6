"""`lqr_pid`: answers each /joint_states with the feedback of the same stamp on /arm/current/feedback.

zoh: the PD (+ integral) current to hold over the step; policy: the law (gain, reference and its rate,
held integral current) for the drive to execute over the step. The gain is designed at start
(`arm_control.flex2.lqr_pid.law_from_config`) and logged; the recorder stores it with the run's parameters.
"""
from __future__ import annotations

import json

from sensor_msgs.msg import JointState
from std_msgs.msg import String

from arm_common import messages
from arm_common.node_runtime import LATCHED_QOS, RUN_QOS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_control.flex2.lqr_pid import DESIGN_WEIGHTS, law_from_config
from arm_control.flex2.parameters import LQR_PID_PARAMETERS
from arm_models.flex2.model import JOINT_NAMES, MOTOR_NAMES


class LqrPidNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("lqr_pid", **node_options)
        c = self.cfg = declare_parameters(self, LQR_PID_PARAMETERS)
        try:
            self.law, design = law_from_config(c)
        except ValueError as err:   # the published K_i does not fit every K
            raise NodeStartError(f"lqr_pid: parameter 'gains' = {c['gains']!r} with integral action: {err} "
                                 "(the published K_i belongs to the published K)") from err
        self.pub = self.create_publisher(JointState, "/arm/current/feedback", RUN_QOS)
        # The design travels with the run: latched, so the recorder stores it whenever it joins.
        self.design_pub = self.create_publisher(String, "/arm/controller_design", LATCHED_QOS)
        self.design_pub.publish(String(data=json.dumps(design)))
        self.get_logger().info(f"gains={c['gains']} K[0,0]={self.law.K[0, 0]:.6g} integral={c['integral']}")
        self.answer_state_and_reference(self.respond, self.pub.publish)

    def check_parameters(self, cfg: dict) -> None:
        """Live weights: only those of the design in use mean anything, and they must give a gain."""
        changed = {name for names in DESIGN_WEIGHTS.values() for name in names if cfg[name] != self.cfg[name]}
        used = set(DESIGN_WEIGHTS.get(cfg["gains"], ()))
        if changed - used:
            raise ValueError(f"{', '.join(sorted(changed - used))} do not apply to gains={cfg['gains']!r} "
                             f"(live weights of this run: {', '.join(sorted(used)) or 'none, K is the published one'})")
        try:
            law_from_config(cfg)
        except Exception as err:   # refused now, rather than failing at the step it would take effect
            raise ValueError(f"these weights give no gain: {err}") from err

    def apply_parameters(self, changes: dict) -> None:
        """The re-designed K from this step on; the integral state is kept (no bump in K_i z)."""
        law, design = law_from_config(self.cfg)
        law.z = self.law.z
        self.law = law
        self.design_pub.publish(String(data=json.dumps(design)))
        self.get_logger().info(f"re-designed: K[0,0]={self.law.K[0, 0]:.6g}")

    def respond(self, stamp, value):
        self.step_boundary(stamp)
        x = messages.state_vector(value["state"], JOINT_NAMES)
        x_ref, rate = messages.reference_vectors(value["reference"], JOINT_NAMES)
        if self.cfg["command"] == "policy":
            out = messages.law_message(stamp, JOINT_NAMES, MOTOR_NAMES, self.law.law(x_ref, rate))
        else:
            out = messages.joint_state(stamp, MOTOR_NAMES, effort=self.law.current(x, x_ref))
        self.law.integrate(x, x_ref, self.cfg["Ts"])
        return out


main = main_for(LqrPidNode)
