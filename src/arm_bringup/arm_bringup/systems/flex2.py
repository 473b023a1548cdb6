"""flex2, the 2-DOF flexible-joint arm: its nodes from the scenario settings, and its middleware-free twin.

    reference ──/arm/reference──▶ lqr_pid ──/arm/current/feedback──▶ current_driver ──▶ sim ──/joint_states──┐
              └──────────────────▶ feedforward ──/arm/current/feedforward──┘   ▲                              │
                                   lqr_pid ◀──────────────────────────────────┴──────────────────────────────┘

`controller` chooses the nodes: pd (lqr_pid alone), pd_ff (with the gravity feedforward), pid_ff (integral
action too). `controller_node=PACKAGE/EXECUTABLE` puts a user's own feedback node in lqr_pid's place
(docs/adding-a-controller.md).

`plant.<name>` (a model parameter: `plant.k_s=480`) sets the simulated plant's value alone, after the shared
`<name>` that every model-holding node gets: the controllers keep the nominal model (robustness studies).
"""
from __future__ import annotations

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_common.parameters import Param, ParameterError, check
from arm_common.system import Conformance, NodeSpec, System
from arm_control.flex2.parameters import FEEDFORWARD_PARAMETERS, LQR_PID_PARAMETERS, REFERENCE_PARAMETERS
from arm_models.flex2.parameters import FLEX2_MODEL_PARAMETERS, PLANT_PREFIX, motor_k_t
from arm_motor_drive.parameters import DRIVER_PARAMETERS, drive_settings
from arm_sim.parameters import sim_schema

CONTROLLERS = ("pd", "pd_ff", "pid_ff")
CONTROLLER_NODE = Param("controller_node", "str", "arm_control/lqr_pid",
                        "the feedback node, PACKAGE/EXECUTABLE: lqr_pid or a user's own (it gets lqr_pid's "
                        "parameters it declares, answers /joint_states on /arm/current/feedback)")


def pick(schema, settings: dict) -> dict:
    """The settings a node's schema declares."""
    names = {p.name for p in schema}
    return {k: v for k, v in settings.items() if k in names}


def flex2_drive_settings(settings: dict) -> dict:
    """The drive parameters of flex2 settings (k_b = the plant's k_t unless given)."""
    return drive_settings(settings, motor_k_t(settings))


def plant_only(settings: dict) -> dict:
    """The `plant.<name>` settings as {name: value}: model parameters that only the sim gets."""
    model = {p.name for p in FLEX2_MODEL_PARAMETERS}
    out = {}
    for key, value in settings.items():
        if key.startswith(PLANT_PREFIX):
            name = key[len(PLANT_PREFIX):]
            if name not in model:
                raise ParameterError(key, value, "plant.<a model parameter>: " + ", ".join(sorted(model)))
            out[name] = value
    return out


def flex2_nodes(settings: dict) -> list[NodeSpec]:
    plant = plant_only(settings)
    s = {k: v for k, v in settings.items() if not k.startswith(PLANT_PREFIX)}
    sim_parameters = sim_schema("flex2")
    controller = s.pop("controller")
    if controller not in CONTROLLERS:
        raise ParameterError("controller", controller, "one of " + ", ".join(map(repr, CONTROLLERS)))
    package, _, executable = check(CONTROLLER_NODE, s.pop("controller_node", CONTROLLER_NODE.default)).partition("/")
    if not package or not executable:
        raise ParameterError("controller_node", settings["controller_node"], "PACKAGE/EXECUTABLE")
    known = {p.name for schema in (REFERENCE_PARAMETERS, LQR_PID_PARAMETERS, FEEDFORWARD_PARAMETERS,
                                   DRIVER_PARAMETERS, sim_parameters) for p in schema} | {"controller", "controller_node"}
    unused = sorted(set(s) - known)
    if unused:
        raise ParameterError(unused[0], settings[unused[0]], "a setting of the flex2 stack: " + ", ".join(sorted(known))
                             + f", or {PLANT_PREFIX}<model parameter>")
    with_ff = controller in ("pd_ff", "pid_ff")
    s["integral"] = controller == "pid_ff"
    nodes = [
        NodeSpec("arm_control", "reference", "reference", pick(REFERENCE_PARAMETERS, s), REFERENCE_PARAMETERS),
        NodeSpec(package, executable, "lqr_pid", pick(LQR_PID_PARAMETERS, s), LQR_PID_PARAMETERS),
    ]
    if with_ff:
        nodes.append(NodeSpec("arm_control", "feedforward", "feedforward", pick(FEEDFORWARD_PARAMETERS, s),
                              FEEDFORWARD_PARAMETERS))
    driver = pick(DRIVER_PARAMETERS, s)
    driver["use_feedforward"] = with_ff
    if driver.get("mode", "ideal") != "ideal" and s.get("command", "policy") != "zoh":
        raise ParameterError("mode", driver["mode"], "'ideal' with command=policy (the electrical drive is a "
                             "sampled current loop: use command=zoh)")
    driver["k_b"] = flex2_drive_settings(s)["k_b"]
    nodes.append(NodeSpec("arm_motor_drive", "current_driver", "current_driver", driver, DRIVER_PARAMETERS))
    sim = {**pick(sim_parameters, s), **plant}
    sim["system"] = "flex2"
    sim["wait_for_nodes"] = ",".join([n.name for n in nodes] + ["recorder"])
    nodes.append(NodeSpec("arm_sim", "sim", "sim", sim, sim_parameters))
    return nodes


def flex2_twin(nodes: list[NodeSpec]):
    """The flex2 loop without middleware, from the nodes' validated parameters and their core objects."""
    from arm_control.flex2.feedforward import LastFeedforward
    from arm_control.flex2.lqr_pid import law_from_config
    from arm_control.flex2.references import reference
    from arm_models.flex2.model import Flex2Params
    from arm_motor_drive.step import DriverStep
    from arm_sim.divergence import DivergenceCheck
    from arm_sim.flex2.plant import plant_from_config
    from arm_sim.twin import run_lockstep

    feedback = next(n for n in nodes if n.name == "lqr_pid")
    if (feedback.package, feedback.executable) != ("arm_control", "lqr_pid"):
        raise ValueError(f"no twin for the user controller {feedback.package}/{feedback.executable}: the twin runs "
                         "lqr_pid's law")
    cfg = {n.name: n.params for n in nodes}
    ref, ctl, drv, sim = cfg["reference"], cfg["lqr_pid"], cfg["current_driver"], cfg["sim"]
    ff = cfg.get("feedforward")
    feedforward = None if ff is None else LastFeedforward(Flex2Params.from_config(ff), ff["feedforward"])
    law, _ = law_from_config(ctl)
    driver = DriverStep.from_config(drv)   # the driver node's step: its law, then the electrical drive
    Ts = sim["Ts"]
    references = []

    def step_law(m):
        x = np.empty(8)
        x[0::2], x[1::2] = m.position, m.velocity
        x_ref, rate = reference(ref["reference"], m.t_ns * 1e-9, ref["set_point"])
        references.append(x_ref)
        fb = law.law(x_ref, rate) if ctl["command"] == "policy" else MotorLaw(current=law.current(x, x_ref))
        current_ff = None if feedforward is None else feedforward(x_ref)
        law.integrate(x, x_ref, ctl["Ts"])
        # What reaches the motors: the law, or the armature's mean current with the step's motor velocities.
        return driver.compose(fb, current_ff, x[[5, 7]])[0]

    run = run_lockstep(plant_from_config(sim), step_law, Ts, sim["duration"], DivergenceCheck(sim["divergence_limit"]))
    references.append(reference(ref["reference"], len(references) * int(round(Ts * 1e9)) * 1e-9,
                                 ref["set_point"])[0])
    run.extra["x_ref"] = np.array(references[:len(run.t)])
    return run


SYSTEM = System(
    name="flex2",
    description="2-DOF arm with flexible joints and DC motors (8 states): LQR PD, integral action, gravity "
                "feedforward",
    joint_names=("link1", "link2", "motor1", "motor2"),
    plant="arm_sim.flex2.plant:plant_from_config",
    sim_parameters="arm_sim.flex2.plant:FLEX2_SIM_PARAMETERS",
    nodes="arm_bringup.systems.flex2:flex2_nodes",
    twin="arm_bringup.systems.flex2:flex2_twin",
    report="arm_analysis.flex2.report",
    geometry="arm_models.flex2.geometry:geometry",
    scenarios="arm_bringup",
    sweeps={"flex2-thesis": "arm_analysis.flex2.study:SWEEP", "flex2-drive": "arm_analysis.flex2.drive_study:SWEEP",
            "flex2-robustness": "arm_analysis.flex2.robustness:SWEEP"},
    conformance=Conformance("flex2-point", {"duration": 0.2, "command": "zoh", "gains": "dlqr",
                                            "variant": "physical", "feedforward": "physical"},
                            {"Ts": 0.005}),
)
