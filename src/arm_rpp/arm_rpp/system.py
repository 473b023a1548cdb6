"""The rpp stack: scenario settings → the nodes of a run (reference, controller, generic driver, sim).

    rpp_reference → /arm/reference ─┐
    sim → /joint_states ────────────┴→ rpp_controller → /arm/current/feedback → current_driver
        → /arm/motor_current (zoh) → sim

Always `zoh`: the controllers are discrete laws whose output is held over the step, and the plant's step is
exact for a held input. `model: design` runs each controller on the model the source designed it on.
"""
from __future__ import annotations

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_common.settings_router import SettingsRouter
from arm_common.system import Conformance, NodeSpec, System
from arm_rpp.controller import DESIGN_MODEL, check_model
from arm_rpp.control_parameters import RPP_CONTROLLER_PARAMETERS, RPP_REFERENCE_PARAMETERS
from arm_rpp.model import JOINT_NAMES
from arm_rpp.parameters import MOTOR_NAMES
from arm_motor_drive.parameters import DRIVER_PARAMETERS, require_ideal_drive
from arm_sim.parameters import sim_schema
# Settings of the stack itself, not of one node: the sim and the driver always get these.
FIXED = {"system": "rpp", "command": "zoh", "use_feedforward": False,
         "joints": ",".join(JOINT_NAMES), "motors": ",".join(MOTOR_NAMES)}
DEFAULT_CONTROLLER = next(p.default for p in RPP_CONTROLLER_PARAMETERS if p.name == "controller")


def rpp_nodes(settings: dict) -> list[NodeSpec]:
    router = SettingsRouter("rpp", {"rpp_reference": RPP_REFERENCE_PARAMETERS,
                                    "rpp_controller": RPP_CONTROLLER_PARAMETERS, "current_driver": DRIVER_PARAMETERS,
                                    "sim": sim_schema("rpp")},
                            derived=frozenset({"wait_for_nodes", *FIXED}))
    router.check(settings)
    require_ideal_drive("rpp", settings)
    s = dict(settings)
    controller = s.get("controller", DEFAULT_CONTROLLER)
    if s.get("model", "design") == "design":
        s["model"] = DESIGN_MODEL.get(controller, "")
    check_model(controller, s["model"])
    s.update(FIXED)
    package = {"rpp_reference": "arm_rpp", "rpp_controller": "arm_rpp", "current_driver": "arm_motor_drive"}
    nodes = [NodeSpec(package[name], name, name, router.params(name, s), router.schemas[name]) for name in package]
    sim = router.params("sim", s)
    sim["wait_for_nodes"] = ",".join([n.name for n in nodes] + ["recorder"])
    nodes.append(NodeSpec("arm_sim", "sim", "sim", sim, router.schemas["sim"]))
    return nodes


def rpp_twin(nodes: list[NodeSpec]):
    """The stack's loop without middleware: the nodes' core objects, from their parameters, in lockstep order."""
    from arm_rpp.controller import controller_from_config
    from arm_rpp.parameters import measured_entries, state_from_measurement
    from arm_motor_drive.driver import driver_from_config
    from arm_sim.divergence import DivergenceCheck
    from arm_common.system import get   # the sim's plant: its own model, or a URDF of it
    from arm_sim.twin import run_lockstep

    cfg = {n.name: n.params for n in nodes}
    ref, ctl, drv, sim = cfg["rpp_reference"], cfg["rpp_controller"], cfg["current_driver"], cfg["sim"]
    controller = controller_from_config(ctl)
    entries = measured_entries(controller.plant)
    driver = driver_from_config(drv)
    reference = np.full(len(JOINT_NAMES), float(ref["step"]))

    def step_law(m):
        x = state_from_measurement(entries, m.names, m.position, m.velocity, controller.plant.n_states)
        return driver.compose(MotorLaw(current=controller.currents(reference, x, ctl["Ts"])), None, drv["Ts"])

    return run_lockstep(get("rpp").make_plant(sim), step_law, sim["Ts"], sim["duration"],
                        DivergenceCheck(sim["divergence_limit"]))


SYSTEM = System(
    name="rpp",
    description="cylindrical RPP arm: PID (parallel and interactive forms) against per-joint LQR",
    joint_names=JOINT_NAMES,
    plant="arm_rpp.plant:plant_from_config",
    sim_parameters="arm_rpp.plant:RPP_SIM_PARAMETERS",
    nodes="arm_rpp.system:rpp_nodes",
    twin="arm_rpp.system:rpp_twin",
    report="arm_rpp.report",
    geometry="arm_rpp.geometry:geometry",
    scenarios="arm_rpp",
    sweeps={"rpp-compare": "arm_rpp.study:SWEEP"},
    conformance=Conformance("rpp-step", {"duration": 0.2}, {"Ts": 0.005}),
)
