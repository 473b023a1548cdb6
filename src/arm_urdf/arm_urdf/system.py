"""Any arm from a URDF as the framework sees it: the nodes of a run from its settings, its twin, and `SYSTEM`.

    reference ──/arm/reference──▶ lqr_pid ──/arm/current/feedback──▶ current_driver ──/arm/motor_current──▶ sim
              └──────────────────▶ feedforward ──/arm/current/feedforward──┘ (lqr with feedforward=gravity)
    sim ──/joint_states──▶ lqr_pid, and /robot_description (latched) for every viewer

The nodes are arm_control's generic reference, lqr_pid and feedforward with system=urdf (arm_urdf.control),
the current driver and the sim, each given the same `urdf` and model settings, so that every one of them builds
the same model from the same file. Always `zoh`: the controllers answer each state with a current per motor.
The driver gets each motor's armature, limit and shaft speed from the file (`arm_urdf.drive`), for every `mode`.
"""
from __future__ import annotations

from dataclasses import replace
from functools import partial

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_common.parameters import Param, ParameterError, check, validate
from arm_common.settings_router import SettingsRouter
from arm_common.system import Conformance, NodeSpec, System
from arm_control.control_design import system_parameter
from arm_motor_drive.parameters import DRIVER_PARAMETERS
from arm_sim.parameters import sim_schema
from arm_urdf.configured_arm import arm_from_config
from arm_urdf.drive import driver_parameters
from arm_urdf.control_parameters import (URDF_FEEDBACK_PARAMETERS, URDF_FEEDFORWARD_PARAMETERS,
                                         URDF_REFERENCE_PARAMETERS)
from arm_urdf.errors import UrdfError

FEEDFORWARD = Param("feedforward", "str", "gravity", "lqr: the gravity current g(q̃)/(N k_t) from the "
                    "feedforward node, or none (the integral or the error then carries gravity)",
                    choices=("gravity", "none"))
# Set by the stack from the arm, never by a user.
DERIVED = frozenset({"system", "wait_for_nodes", "command", "use_feedforward", "joints", "motors", "motor_joints",
                     "reductions", "motor_R_a", "motor_L_a", "motor_k_b", "motor_current_limit"})
# The drive's scalars that the file gives per motor: the <arm:motor> attribute of each.
FROM_THE_FILE = {"R_a": "resistance", "L_a": "inductance", "k_b": "torque_constant"}


def urdf_nodes(settings: dict, system: str = "urdf", default_urdf: str = "") -> list[NodeSpec]:
    """reference, lqr_pid, [feedforward,] current_driver, sim of `system` (the urdf system, or a user's made by
    `urdf_system`); ParameterError (one line) for a bad setting or a URDF that cannot be modelled, before any
    process starts."""
    arm = (system_parameter(),)
    router = SettingsRouter(system, {"reference": arm + URDF_REFERENCE_PARAMETERS,
                                     "lqr_pid": arm + URDF_FEEDBACK_PARAMETERS,
                                     "feedforward": arm + URDF_FEEDFORWARD_PARAMETERS,
                                     "current_driver": DRIVER_PARAMETERS, "sim": sim_schema(system)},
                            stack=frozenset({"feedforward"}), derived=DERIVED)
    router.check(settings)
    refuse_file_values(settings, system)
    s = {"urdf": default_urdf, **settings}
    with_ff = check(FEEDFORWARD, s.pop("feedforward", FEEDFORWARD.default)) == "gravity" \
        and s.get("controller", "lqr") == "lqr"
    model = checked_model(router, s, system)
    s.update(system=system, command="zoh", use_feedforward=with_ff, joints=",".join(model.joint_names),
             motors=",".join(model.motor_names), **driver_parameters(model))
    names = ["reference", "lqr_pid"] + (["feedforward"] if with_ff else []) + ["current_driver"]
    package = {"current_driver": "arm_motor_drive"}
    nodes = [NodeSpec(package.get(n, "arm_control"), n, n, router.params(n, s), router.schemas[n]) for n in names]
    sim = router.params("sim", s)
    sim["wait_for_nodes"] = ",".join(names + ["recorder"])
    nodes.append(NodeSpec("arm_sim", "sim", "sim", sim, router.schemas["sim"]))
    return nodes


def refuse_file_values(settings: dict, system: str) -> None:
    """ParameterError for a drive scalar the URDF gives per motor (a setting would silently lose to the file)."""
    for name, attribute in FROM_THE_FILE.items():
        if name in settings:
            raise ParameterError(name, settings[name], f"only in the URDF for {system}: each motor's "
                                 f"<arm:motor {attribute}>")


def checked_model(router: SettingsRouter, settings: dict, system: str):
    """The model of the settings, and the controller designed on it, once here: a file that is not a URDF, a
    missing mesh, a joint without the limits the design needs, a set point outside the limits, stop the run
    before anything starts (the nodes would each stop on it)."""
    from arm_urdf.control import feedback
    config = validate(router.schemas["lqr_pid"], router.params("lqr_pid", {**settings, "system": system}))
    try:
        model = arm_from_config(config)
        feedback(config)
    except UrdfError as err:
        raise ParameterError("urdf", config["urdf"], f"a URDF the stack can model: {err}") from err
    except ValueError as err:
        if isinstance(err, ParameterError):
            raise
        raise ParameterError("controller", config["controller"], f"a design the model allows: {err}") from err
    return model


def urdf_twin(nodes: list[NodeSpec]):
    """The same loop without middleware, from the nodes' validated parameters and their core objects."""
    from arm_common import system
    from arm_motor_drive.step import DriverStep
    from arm_sim.divergence import DivergenceCheck
    from arm_sim.twin import run_lockstep
    from arm_urdf import control, references

    cfg = {n.name: n.params for n in nodes}
    ref, ctl, drv, sim = cfg["reference"], cfg["lqr_pid"], cfg["current_driver"], cfg["sim"]
    model = arm_from_config(ref)
    law, _ = control.feedback(ctl)
    feedforward = control.feedforward(cfg["feedforward"]) if "feedforward" in cfg else None
    driver = DriverStep.from_config(drv)
    speed_of = motor_speeds(driver, model.joint_names)
    references_sent = []

    def step_law(m):
        x = np.empty(2 * len(m.position))
        x[0::2], x[1::2] = m.position, m.velocity
        x_ref, rate = references.reference(model, ref, m.t_ns * 1e-9)
        references_sent.append(x_ref)
        fb = MotorLaw(current=law.current(x, x_ref, rate))
        current_ff = None if feedforward is None else feedforward(x_ref)
        law.integrate(x, x_ref, ctl["Ts"])
        return driver.compose(fb, current_ff, speed_of(m.velocity))[0]

    run = run_lockstep(system.get(sim["system"]).make_plant(sim), step_law, sim["Ts"], sim["duration"],
                       DivergenceCheck(sim["divergence_limit"]))
    references_sent.append(references.reference(model, ref, len(references_sent) * sim["Ts"])[0])   # the last state's
    run.extra["x_ref"] = np.array(references_sent[:len(run.t)])
    return run


def motor_speeds(driver, joint_names):
    """velocity of the published joints -> each motor's shaft speed ω = N v (None: an ideal drive reads none),
    as the driver node reads it from /joint_states."""
    if driver.drive is None:
        return lambda velocity: None
    index = driver.speeds.indices(joint_names)
    return lambda velocity: driver.speeds.of(np.asarray(velocity)[index])


def description_text(config: dict) -> str:
    from arm_urdf import builtin
    return builtin.text(config["urdf"])


def urdf_system(name: str, urdf: str, description: str, scenarios: str, conformance: Conformance | None = None,
                sweeps: dict | None = None) -> System:
    """A system of a user's own package for the arm of one URDF: every layout, clock, the recorder, `arm
    analyze`, sweeps and the conformance suite, as the built-in systems. In the package's system.py:

        SYSTEM = urdf_system("my_arm", "package://my_arm/urdf/my_arm.urdf", "my arm, series-elastic", "my_arm",
                             Conformance("my_arm-hold", {"duration": 0.2}))

    and in its setup.py `entry_points={"arm.systems": ["my_arm = my_arm.system:SYSTEM"]}`; its scenarios (in the
    package's scenarios/ folder) name `system: my_arm` and may leave `urdf` out."""
    return replace(SYSTEM, name=name, description=description, scenarios=scenarios, conformance=conformance,
                   sweeps=dict(sweeps or {}), nodes=partial(urdf_nodes, system=name, default_urdf=urdf))


SYSTEM = System(
    name="urdf",
    description="any arm from a URDF, its motors and elastic transmissions declared in the file: LQR, PD with "
                "gravity compensation or computed torque, designed from the model",
    joint_names=(),   # the file's: no fixed set (a recording names its system in its metadata)
    plant="arm_urdf.plant:plant_from_config",
    sim_parameters="arm_urdf.parameters:URDF_SIM_PARAMETERS",
    nodes="arm_urdf.system:urdf_nodes",
    twin="arm_urdf.system:urdf_twin",
    report="arm_urdf.report",
    geometry="arm_urdf.geometry:geometry",
    control="arm_urdf.control:CONTROL",
    robot_description="arm_urdf.system:description_text",
    scenarios="arm_urdf",
    sweeps={"panda-elasticity": "arm_urdf.study:SWEEP"},
    conformance=Conformance("urdf-point", {"duration": 0.2, "move_start": 0.0, "move_time": 0.2}, {"Ts": 0.005}),
)
