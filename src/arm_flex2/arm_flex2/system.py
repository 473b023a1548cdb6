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
from arm_common.parameters import Param, ParameterError, check, validate
from arm_common.settings_router import SettingsRouter
from arm_common.system import Conformance, NodeSpec, System
from arm_control.control_design import system_parameter
from arm_flex2.control_parameters import FEEDFORWARD_PARAMETERS, LQR_PID_PARAMETERS, REFERENCE_PARAMETERS
from arm_flex2.parameters import FLEX2_MODEL_PARAMETERS, PLANT_PREFIX, motor_k_t
from arm_motor_drive.motors import check_motor_arrays
from arm_motor_drive.parameters import DRIVER_PARAMETERS, drive_settings
from arm_sim.parameters import sim_schema

CONTROLLERS = ("pd", "pd_ff", "pid_ff")
CONTROLLER_NODE = Param("controller_node", "str", "arm_control/lqr_pid",
                        "the feedback node, PACKAGE/EXECUTABLE: lqr_pid or a user's own (it gets lqr_pid's "
                        "parameters it declares, answers /joint_states on /arm/current/feedback)")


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


def feedback_executable(s: dict) -> tuple[str, str]:
    """(package, executable) of the feedback node: `controller_node` (taken out of `s`), lqr_pid's by default."""
    given = check(CONTROLLER_NODE, s.pop("controller_node", CONTROLLER_NODE.default))
    package, _, executable = given.partition("/")
    if not package or not executable:
        raise ParameterError("controller_node", given, "PACKAGE/EXECUTABLE")
    return package, executable


def _router(sim_parameters) -> SettingsRouter:
    arm = (system_parameter(),)   # arm_control's nodes serve any arm: this one is flex2
    return SettingsRouter("flex2", {"reference": arm + REFERENCE_PARAMETERS, "lqr_pid": arm + LQR_PID_PARAMETERS,
                                    "feedforward": arm + FEEDFORWARD_PARAMETERS,
                                    "current_driver": DRIVER_PARAMETERS, "sim": sim_parameters},
                          stack=frozenset({"controller", "controller_node"}),
                          derived=frozenset({"system", "wait_for_nodes", "integral", "use_feedforward"}))


def _driver_params(router: SettingsRouter, s: dict, with_ff: bool) -> dict:
    """The driver's parameters: with the feedforward input when a feedforward runs, k_b the plant's k_t."""
    driver = router.params("current_driver", s)
    driver["use_feedforward"] = with_ff
    if driver.get("mode", "ideal") != "ideal" and s.get("command", "policy") != "zoh":
        raise ParameterError("mode", driver["mode"], "'ideal' with command=policy (the electrical drive is a "
                             "sampled current loop: use command=zoh)")
    driver["k_b"] = flex2_drive_settings(s)["k_b"]
    check_motor_arrays(validate(DRIVER_PARAMETERS, driver))   # refused before the run, in every mode
    return driver


def _feedback_params(router: SettingsRouter, s: dict, package: str, executable: str) -> dict:
    """lqr_pid's parameters; a user's own node serves flex2 alone, so it is not told which arm it serves."""
    params = router.params("lqr_pid", s)
    if (package, executable) != ("arm_control", "lqr_pid"):
        params.pop("system", None)
    return params


def flex2_nodes(settings: dict) -> list[NodeSpec]:
    """reference, feedback, (feedforward,) driver and sim (the sim last), their parameters unvalidated;
    ParameterError for a bad setting."""
    plant = plant_only(settings)
    s = {k: v for k, v in settings.items() if not k.startswith(PLANT_PREFIX)}
    controller = s.pop("controller")
    if controller not in CONTROLLERS:
        raise ParameterError("controller", controller, "one of " + ", ".join(map(repr, CONTROLLERS)))
    package, executable = feedback_executable(s)
    sim_parameters = sim_schema("flex2")
    router = _router(sim_parameters)
    router.check(s, f", or {PLANT_PREFIX}<model parameter>")
    with_ff = controller in ("pd_ff", "pid_ff")
    s.update(integral=controller == "pid_ff", system="flex2")
    nodes = [NodeSpec("arm_control", "reference", "reference", router.params("reference", s),
                      router.schemas["reference"]),
             NodeSpec(package, executable, "lqr_pid", _feedback_params(router, s, package, executable),
                      router.schemas["lqr_pid"])]
    if with_ff:
        nodes.append(NodeSpec("arm_control", "feedforward", "feedforward", router.params("feedforward", s),
                              router.schemas["feedforward"]))
    nodes.append(NodeSpec("arm_motor_drive", "current_driver", "current_driver", _driver_params(router, s, with_ff),
                          DRIVER_PARAMETERS))
    sim = {**router.params("sim", s), **plant}
    sim["wait_for_nodes"] = ",".join([n.name for n in nodes] + ["recorder"])
    nodes.append(NodeSpec("arm_sim", "sim", "sim", sim, sim_parameters))
    return nodes


def _step_law(cfg: dict, references: list):
    """The nodes' answer to each measured state, from their validated parameters and their own core objects:
    the reference of the step (kept in `references`), the feedback law, the feedforward, the driver."""
    from arm_flex2.control import law_from_config
    from arm_flex2.feedforward import LastFeedforward
    from arm_flex2.model import Flex2Params
    from arm_flex2.references import reference
    from arm_motor_drive.step import DriverStep

    ref, ctl, ff = cfg["reference"], cfg["lqr_pid"], cfg.get("feedforward")
    feedforward = None if ff is None else LastFeedforward(Flex2Params.from_config(ff), ff["feedforward"])
    law, _ = law_from_config(ctl)
    driver = DriverStep.from_config(cfg["current_driver"])   # the driver node's step: its law, then the drive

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
    return step_law


def flex2_twin(nodes: list[NodeSpec]):
    """The flex2 loop without middleware, from the nodes' validated parameters and their core objects; the
    reference of every step in `extra["x_ref"]`."""
    from arm_common.system import get   # the sim's plant: its own model, or a URDF of it
    from arm_flex2.references import reference
    from arm_sim.divergence import DivergenceCheck
    from arm_sim.twin import run_lockstep

    feedback = next(n for n in nodes if n.name == "lqr_pid")
    if (feedback.package, feedback.executable) != ("arm_control", "lqr_pid"):
        raise ValueError(f"no twin for the user controller {feedback.package}/{feedback.executable}: the twin runs "
                         "lqr_pid's law")
    cfg = {n.name: n.params for n in nodes}
    ref, sim = cfg["reference"], cfg["sim"]
    Ts = sim["Ts"]
    references = []
    run = run_lockstep(get("flex2").make_plant(sim), _step_law(cfg, references), Ts, sim["duration"],
                       DivergenceCheck(sim["divergence_limit"]))
    references.append(reference(ref["reference"], len(references) * int(round(Ts * 1e9)) * 1e-9,
                                 ref["set_point"])[0])
    run.extra["x_ref"] = np.array(references[:len(run.t)])
    return run


SYSTEM = System(
    name="flex2",
    description="2-DOF arm with flexible joints and DC motors (8 states): LQR PD, integral action, gravity "
                "feedforward",
    joint_names=("link1", "link2", "motor1", "motor2"),
    plant="arm_flex2.plant:plant_from_config",
    sim_parameters="arm_flex2.plant:FLEX2_SIM_PARAMETERS",
    nodes="arm_flex2.system:flex2_nodes",
    twin="arm_flex2.system:flex2_twin",
    report="arm_flex2.report",
    geometry="arm_flex2.geometry:geometry",
    control="arm_flex2.control:CONTROL",
    scenarios="arm_flex2",
    sweeps={"flex2-thesis": "arm_flex2.studies.thesis:SWEEP", "flex2-drive": "arm_flex2.studies.drive:SWEEP",
            "flex2-robustness": "arm_flex2.studies.robustness:SWEEP"},
    conformance=Conformance("flex2-point", {"duration": 0.2, "command": "zoh", "gains": "dlqr",
                                            "variant": "physical", "feedforward": "physical"},
                            {"Ts": 0.005}),
)
