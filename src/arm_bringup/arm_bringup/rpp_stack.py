"""The rpp stack: scenario settings → the nodes of a run (reference, controller, generic driver, sim).

    rpp_reference → /arm/reference ─┐
    sim → /joint_states ────────────┴→ rpp_controller → /arm/current/feedback → current_driver
        → /arm/motor_current (zoh) → sim

Always `zoh`: the controllers are discrete laws whose output is held over the step, and the plant's step is
exact for a held input. `model: design` runs each controller on the model the source designed it on.
"""
from __future__ import annotations

from arm_bringup.stacks import NodeSpec, require_ideal_drive
from arm_common.parameters import ParameterError
from arm_control.rpp_controller import DESIGN_MODEL, check_model
from arm_control.rpp_parameters import RPP_CONTROLLER_PARAMETERS, RPP_REFERENCE_PARAMETERS
from arm_motor_drive.parameters import DRIVER_PARAMETERS
from arm_sim.plants import sim_schema
from arm_sim.rpp_model import JOINT_NAMES
from arm_sim.rpp_plant import MOTOR_NAMES

SIM_PARAMETERS = sim_schema("rpp")
# Settings of the stack itself, not of one node: the sim and the driver always get these.
FIXED = {"system": "rpp", "command": "zoh", "use_feedforward": False,
         "joints": ",".join(JOINT_NAMES), "motors": ",".join(MOTOR_NAMES)}
SCHEMAS = (RPP_REFERENCE_PARAMETERS, RPP_CONTROLLER_PARAMETERS, DRIVER_PARAMETERS, SIM_PARAMETERS)
SETTABLE = {p.name for schema in SCHEMAS for p in schema} - {"wait_for_nodes", *FIXED}
DEFAULT_CONTROLLER = next(p.default for p in RPP_CONTROLLER_PARAMETERS if p.name == "controller")


def _pick(schema, settings: dict) -> dict:
    names = {p.name for p in schema}
    return {k: v for k, v in settings.items() if k in names}


def rpp_nodes(settings: dict) -> list[NodeSpec]:
    unused = sorted(set(settings) - SETTABLE)
    if unused:
        raise ParameterError(unused[0], settings[unused[0]],
                             "a setting of the rpp stack: " + ", ".join(sorted(SETTABLE)))
    require_ideal_drive("rpp", settings)
    s = dict(settings)
    controller = s.get("controller", DEFAULT_CONTROLLER)
    if s.get("model", "design") == "design":
        s["model"] = DESIGN_MODEL.get(controller, "")
    check_model(controller, s["model"])
    s.update(FIXED)
    nodes = [
        NodeSpec("arm_control", "rpp_reference", "rpp_reference", _pick(RPP_REFERENCE_PARAMETERS, s),
                 RPP_REFERENCE_PARAMETERS),
        NodeSpec("arm_control", "rpp_controller", "rpp_controller", _pick(RPP_CONTROLLER_PARAMETERS, s),
                 RPP_CONTROLLER_PARAMETERS),
        NodeSpec("arm_motor_drive", "current_driver", "current_driver", _pick(DRIVER_PARAMETERS, s),
                 DRIVER_PARAMETERS),
    ]
    sim = _pick(SIM_PARAMETERS, s)
    sim["wait_for_nodes"] = ",".join([n.name for n in nodes] + ["recorder"])
    nodes.append(NodeSpec("arm_sim", "sim", "sim", sim, SIM_PARAMETERS))
    return nodes
