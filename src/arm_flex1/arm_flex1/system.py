"""flex1 as the framework sees it: the nodes of a run from its settings, its twin, and `SYSTEM`.

    sim ──/joint_states──▶ flex1_controller ──/arm/current/feedback──▶ current_driver ──/arm/motor_current──▶ sim

Always `zoh`: the controller answers each state with one current, held over the step. Any parameter of a node
may be set; the model's parameters (I, J, k, M, L, g, k_t, b, b_link) go to the controller and the sim alike,
so the controller designs on the plant it drives. `plant.<name>` (e.g. `plant.k=80`) sets the simulated plant's
value alone: the controller keeps the nominal model (a robustness test).
"""
from __future__ import annotations

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_common.parameters import ParameterError, validate
from arm_common.settings_router import SettingsRouter
from arm_common.system import Conformance, NodeSpec, System
from arm_flex1.controller import FLEX1_CONTROLLER_PARAMETERS, controller_from_config
from arm_flex1.model import FLEX1_MODEL_PARAMETERS, JOINT_NAMES, MOTOR_NAMES
from arm_motor_drive.parameters import DRIVER_PARAMETERS, require_ideal_drive
from arm_sim.parameters import sim_schema

# Set by the stack, never by a user: the sim and the driver always get these.
FIXED = {"system": "flex1", "command": "zoh", "use_feedforward": False,
         "joints": ",".join(JOINT_NAMES), "motors": ",".join(MOTOR_NAMES)}
PLANT_PREFIX = "plant."


def flex1_nodes(settings: dict) -> list[NodeSpec]:
    """controller, driver, sim (the sim last), their parameters unvalidated; ParameterError for a bad setting."""
    router = SettingsRouter("flex1", {"flex1_controller": FLEX1_CONTROLLER_PARAMETERS,
                                      "current_driver": DRIVER_PARAMETERS, "sim": sim_schema("flex1")},
                            derived=frozenset({"wait_for_nodes", *FIXED}),
                            prefixed=tuple(PLANT_PREFIX + p.name for p in FLEX1_MODEL_PARAMETERS))
    router.check(settings)
    require_ideal_drive("flex1", settings)
    s = {**settings, **FIXED}
    controller = router.params("flex1_controller", s)
    try:   # weights without a stabilising LQR stop the run here, before any process starts
        controller_from_config(validate(FLEX1_CONTROLLER_PARAMETERS, controller))
    except ValueError as err:
        if isinstance(err, ParameterError):
            raise
        raise ParameterError("Q", controller.get("Q"), f"weights with a stabilising LQR ({err})") from err
    nodes = [
        NodeSpec("arm_flex1", "flex1_controller", "flex1_controller", controller, FLEX1_CONTROLLER_PARAMETERS),
        NodeSpec("arm_motor_drive", "current_driver", "current_driver", router.params("current_driver", s),
                 DRIVER_PARAMETERS),
    ]
    sim = {**router.params("sim", s),
           **{k[len(PLANT_PREFIX):]: v for k, v in s.items() if k.startswith(PLANT_PREFIX)}}
    sim["wait_for_nodes"] = ",".join([n.name for n in nodes] + ["recorder"])
    nodes.append(NodeSpec("arm_sim", "sim", "sim", sim, router.schemas["sim"]))
    return nodes


def flex1_twin(nodes: list[NodeSpec]):
    """The same loop without middleware, from the nodes' validated parameters and the nodes' own objects."""
    from arm_flex1.controller import controller_from_config, state_of
    from arm_common.system import get   # the sim's plant: its own model, or a URDF of it
    from arm_motor_drive.driver import driver_from_config
    from arm_sim.divergence import DivergenceCheck
    from arm_sim.twin import run_lockstep

    cfg = {n.name: n.params for n in nodes}
    ctl, drv, sim = cfg["flex1_controller"], cfg["current_driver"], cfg["sim"]
    law, _ = controller_from_config(ctl)
    driver = driver_from_config(drv)

    def step_law(m):
        feedback = MotorLaw(current=np.array([law.current(state_of(m.position, m.velocity))]))
        return driver.compose(feedback, None, drv["Ts"])

    run = run_lockstep(get("flex1").make_plant(sim), step_law, sim["Ts"], sim["duration"],
                       DivergenceCheck(sim["divergence_limit"]))
    run.extra["x_star"] = law.x_star
    return run


SYSTEM = System(
    name="flex1",
    description="single-link arm with a flexible joint and a DC motor (Spong's model, 4 states): LQR about the "
                "set point with gravity feedforward",
    joint_names=JOINT_NAMES,
    plant="arm_flex1.plant:plant_from_config",
    sim_parameters="arm_flex1.plant:FLEX1_SIM_PARAMETERS",
    nodes="arm_flex1.system:flex1_nodes",
    twin="arm_flex1.system:flex1_twin",
    report="arm_flex1.report",
    geometry="arm_flex1.geometry:geometry",
    scenarios="arm_flex1",
    sweeps={"flex1-weights": "arm_flex1.study:SWEEP"},
    conformance=Conformance("flex1-step", {"duration": 0.2}, {"Ts": 0.005}),
)
