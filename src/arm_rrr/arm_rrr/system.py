"""The rrr stack: scenario settings → the optimum of the case (before any process starts) → the nodes.

    rrr_reference ──/arm/reference (q, q̇, q̈, planned τ)──▶ rrr_controller ──/arm/current/feedback (τ/k_t)──▶
    current_driver (zoh) ──/arm/motor_current──▶ sim (RrrPlant, τ = k_t i) ──/joint_states──▶ rrr_controller

`rrr_nodes` settles what the case leaves open (`arm_rrr.stack_settings.plan_case`: a case that optimises k, α_1A
or the vertex orientations runs its optimisation here, or reads it from the cache), and the nodes get the optimum
as parameters. A bad or unreachable setting raises ParameterError (exit 2) before anything starts. `rrr_twin` is
the same loop without middleware, from the nodes' resolved parameters: the oracle of the integration test.
"""
from __future__ import annotations

import sys

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_common.settings_router import SettingsRouter
from arm_common.system import Conformance, NodeSpec, System
from arm_motor_drive.parameters import DRIVER_PARAMETERS, require_ideal_drive
from arm_rrr.control_parameters import RRR_CONTROLLER_PARAMETERS, RRR_REFERENCE_PARAMETERS
from arm_rrr.parameters import JOINT_NAMES, MOTOR_NAMES
from arm_rrr.planning.case_runner import CaseResult
from arm_rrr.progress_printer import describe_result
from arm_rrr.stack_settings import STACK_SETTINGS, plan_case, planning_settings
from arm_sim.parameters import sim_schema

# Node parameters the stack sets from the case and the path (k and the orientations come from the case or
# from `k`, `alpha_1a_deg`; the sim runs one step more than the planned `duration`).
STACK_SET = {"method", "k", "alpha_1a", "later_alphas", "joints", "motors", "command", "use_feedforward", "system",
             "q0", "wait_for_nodes"}
PACKAGE = {"rrr_reference": "arm_rrr", "rrr_controller": "arm_rrr", "current_driver": "arm_motor_drive",
           "sim": "arm_sim"}


def node_schemas() -> tuple:
    """(node name, its schema) of every rrr node, the sim last (its schema comes from the registry)."""
    return (("rrr_reference", RRR_REFERENCE_PARAMETERS), ("rrr_controller", RRR_CONTROLLER_PARAMETERS),
            ("current_driver", DRIVER_PARAMETERS), ("sim", sim_schema("rrr")))


def _say_plan(result: CaseResult, planning: dict) -> None:
    print(f"rrr {result.name}: {result.case.method}, {describe_result(result)}"
          + (" (optimised)" if result.case.optimise else "")
          + f"; planned E = {result.E:.4f} N m, max|tau| = {np.round(result.tau_max, 2).tolist()} N m "
          f"({planning['mass_matrix']} mass matrix)", file=sys.stderr, flush=True)


def _derived_parameters(params: dict, result: CaseResult, planning: dict, schemas) -> None:
    """What the stack sets in each node's parameters: the case's settled inputs for the reference, the drive's
    layout, and the sim's start on the planned pose."""
    params["rrr_reference"].update(method=result.case.method, k=0.0 if result.k is None else result.k,
                                   alpha_1a=result.alpha_1a, **planning)
    if result.vertex_alphas is not None:
        params["rrr_reference"]["later_alphas"] = list(result.vertex_alphas[1:])
    params["current_driver"].update(joints=",".join(JOINT_NAMES), motors=",".join(MOTOR_NAMES), command="zoh",
                                    use_feedforward=False, Ts=planning["Ts"])
    # One step more than the path: every planned sample t_0 … t_N gets its torque applied, as the source
    # evaluates τ at all N + 1 samples.
    params["sim"].update(system="rrr", command="zoh", Ts=planning["Ts"],
                         duration=planning["duration"] + planning["Ts"], q0=result.trajectory.q[0].tolist(),
                         wait_for_nodes=",".join([name for name, _ in schemas[:-1]] + ["recorder"]))


def rrr_nodes(settings: dict) -> list:
    """The nodes of an rrr run. Any parameter of a node may be set (it goes to every node that declares it, the
    arm's model to planner, controller and sim alike) except those the stack derives from the case (STACK_SET)."""
    s = dict(settings)
    schemas = node_schemas()
    router = SettingsRouter("rrr", dict(schemas), stack=frozenset(p.name for p in STACK_SETTINGS),
                            derived=frozenset(STACK_SET))
    router.check(s)
    require_ideal_drive("rrr", s)
    result = plan_case(s)
    planning = planning_settings(s)
    _say_plan(result, planning)
    params = {name: router.params(name, s) for name, _ in schemas}
    _derived_parameters(params, result, planning, schemas)
    return [NodeSpec(PACKAGE[name], name, name, params[name], schema) for name, schema in schemas]


def rrr_twin(nodes: list[NodeSpec]):
    """The stack's loop without middleware: the nodes' core objects, from their parameters, in lockstep order."""
    from arm_rrr.computed_torque import controller_from_config
    from arm_rrr.planning.planner import trajectory_from_config
    from arm_motor_drive.driver import driver_from_config
    from arm_sim.divergence import DivergenceCheck
    from arm_common.system import get   # the sim's plant: its own model, or a URDF of it
    from arm_sim.twin import run_lockstep

    cfg = {n.name: n.params for n in nodes}
    ref, ctl, drv, sim = cfg["rrr_reference"], cfg["rrr_controller"], cfg["current_driver"], cfg["sim"]
    trajectory = trajectory_from_config(ref)
    law = controller_from_config(ctl)
    driver = driver_from_config(drv)

    def step_law(m):
        i = trajectory.index_at(m.t_ns * 1e-9)
        tau = law.torque(m.position, m.velocity, trajectory.q[i], trajectory.qd[i], trajectory.qdd[i])
        return driver.compose(MotorLaw(current=tau / ctl["k_t"]), None, drv["Ts"])

    run = run_lockstep(get("rrr").make_plant(sim), step_law, sim["Ts"], sim["duration"],
                       DivergenceCheck(sim["divergence_limit"]))
    run.extra["trajectory"] = trajectory
    return run


SYSTEM = System(
    name="rrr",
    description="3-DOF planar redundant arm on a square path: redundancy resolved locally or globally (Table 4)",
    joint_names=JOINT_NAMES,
    plant="arm_rrr.plant:plant_from_config",
    sim_parameters="arm_rrr.plant:RRR_SIM_PARAMETERS",
    nodes="arm_rrr.system:rrr_nodes",
    twin="arm_rrr.system:rrr_twin",
    report="arm_rrr.report",
    geometry="arm_rrr.geometry:geometry",
    scenarios="arm_rrr",
    sweeps={"rrr-table4": "arm_rrr.study:SWEEP"},
    conformance=Conformance("rrr-square", {"case": "1a", "duration": 0.2}, {"Ts": 0.005}),
)
