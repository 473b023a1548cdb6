"""`rpp_controller`: answers each /joint_states with the motor currents of the same stamp on /arm/current/feedback.

A thin adapter over ``arm_rpp.controller.RppController``: the state and the reference of t_k are paired by stamp,
the whole plant state is rebuilt from /joint_states (``arm_rpp.parameters.state_from_measurement``), and the
currents u/k_t to hold over [t_k, t_k+1) go to the driver (zoh). A state already answered (the sim re-sent it) is
answered from the cache, so a PID integral never advances twice. The design (gains, poles, options) is
published once, latched, on /arm/controller_design.
"""
from __future__ import annotations


from sensor_msgs.msg import JointState
from std_msgs.msg import String

from arm_common import messages, strict_json
from arm_common.node_runtime import LATCHED_QOS, RUN_QOS, LockstepNode, NodeStartError, declare_parameters, main_for
from arm_common.parameters import ParameterError
from arm_rpp.controller import controller_from_config
from arm_rpp.control_parameters import RPP_CONTROLLER_PARAMETERS
from arm_rpp.model import JOINT_NAMES
from arm_rpp.parameters import MOTOR_NAMES, measured_entries, state_from_measurement


class RppControllerNode(LockstepNode):
    def __init__(self, **node_options):
        super().__init__("rpp_controller", **node_options)
        c = self.cfg = declare_parameters(self, RPP_CONTROLLER_PARAMETERS)
        try:
            self.controller = controller_from_config(c)
        except ParameterError as err:
            raise NodeStartError(f"rpp_controller: {err}") from err
        self.entries = measured_entries(self.controller.plant)
        self.pub = self.create_publisher(JointState, "/arm/current/feedback", RUN_QOS)
        self.design_pub = self.create_publisher(String, "/arm/controller_design", LATCHED_QOS)
        design = {**self.controller.design(), "command": "zoh", "Ts": c["Ts"]}
        self.design_pub.publish(String(data=strict_json.dumps(design)))
        self.get_logger().info(f"controller={c['controller']} model={c['model']}")
        self.answer_state_and_reference(self.respond, self.pub.publish)

    def respond(self, stamp, value):
        state = value["state"]
        x = state_from_measurement(self.entries, state.name, state.position, state.velocity,
                                   self.controller.plant.n_states)
        reference = messages.reference_vectors(value["reference"], JOINT_NAMES)[0][0::2]
        return messages.joint_state(stamp, MOTOR_NAMES, effort=self.controller.currents(reference, x, self.cfg["Ts"]))


main = main_for(RppControllerNode)
