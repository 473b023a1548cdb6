"""The rrr stack: scenario settings → the optimum of the case (before any process starts) → the nodes.

    rrr_reference ──/arm/reference (q, q̇, q̈, planned τ)──▶ rrr_controller ──/arm/current/feedback (τ/k_t)──▶
    current_driver (zoh) ──/arm/motor_current──▶ sim (RrrPlant, τ = k_t i) ──/joint_states──▶ rrr_controller

`rrr_nodes` settles what the case leaves open: a Table 4 case that optimises (k, α_1A or the vertex orientations)
runs DE + SLSQP here (`rrr_planning.run_case`, progress on stderr), cached by its inputs in $ARM_CACHE_DIR or
bags/.cache/rrr, and the nodes get the optimum as parameters. A bad or unreachable setting raises ParameterError
(exit 2) before anything starts. `rrr_twin` is the same loop without middleware, from the nodes'
resolved parameters: the oracle of the integration test.
"""
from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from arm_common.errors import Interrupted
from arm_common.paths import bags_dir
from arm_common.stop_request import StopOnSignal
from arm_common.motor_law import MotorLaw
from arm_common.parameters import Param, ParameterError, check
from arm_common.system import Conformance, NodeSpec, System
from arm_control.rrr.parameters import RRR_CONTROLLER_PARAMETERS, RRR_REFERENCE_PARAMETERS
from arm_control.rrr.planning import (LOCAL_METHODS, SQUARE_VERTICES, TABLE4_CASES, CaseResult,
                                      OptimisationInterrupted, OptimisationProgress, OptimiserSettings, run_case)
from arm_motor_drive.parameters import DRIVER_PARAMETERS, require_ideal_drive
from arm_sim.parameters import sim_schema
from arm_models.rrr.model import orientation_range
from arm_models.rrr.parameters import JOINT_NAMES, MOTOR_NAMES, RRR_MODEL_PARAMETERS, model_from_config

# Settings of the stack itself (the nodes' own are checked against their schemas).
CASE = Param("case", "str", "1a", "row of Table 4", choices=tuple(TABLE4_CASES))
K = Param("k", "float", 0.0, "gravity weight (null: the case's)", min=0.0, max=1.0)
ALPHA_1A_DEG = Param("alpha_1a_deg", "float", 0.0, "initial orientation (null: the case's)", "deg",
                     min=-180.0, max=180.0)
OPTIMISER = (
    Param("opt_generations", "int", 40, "differential-evolution generations", min=1, max=100_000),
    Param("opt_population", "int", 60, "about this many DE members per generation", min=4, max=100_000),
    Param("opt_polish_iterations", "int", 30, "SLSQP iterations after DE (0: no polish)", min=0, max=100_000),
    Param("opt_seed", "int", 0, "DE seed", min=0, max=2 ** 31 - 1),
)
STACK_SETTINGS = (CASE, K, ALPHA_1A_DEG) + OPTIMISER
PLANNING_SETTINGS = ("mass_matrix", "Ts", "duration")            # the planner's and the reference node's


def node_schemas() -> tuple:
    """(node name, its schema) of every rrr node, the sim last (its schema comes from the registry)."""
    return (("rrr_reference", RRR_REFERENCE_PARAMETERS), ("rrr_controller", RRR_CONTROLLER_PARAMETERS),
            ("current_driver", DRIVER_PARAMETERS), ("sim", sim_schema("rrr")))


# Node parameters the stack sets from the case and the path (k and the orientations come from the case or
# from `k`, `alpha_1a_deg`; the sim runs one step more than the planned `duration`).
STACK_SET = {"method", "k", "alpha_1a", "later_alphas", "joints", "motors", "command", "use_feedforward", "system",
             "q0", "wait_for_nodes"}


def cache_dir() -> Path:
    """$ARM_CACHE_DIR, else bags/.cache/rrr of the repository (the bags directory `arm` writes to)."""
    if os.environ.get("ARM_CACHE_DIR"):
        return Path(os.environ["ARM_CACHE_DIR"])
    return bags_dir() / ".cache" / "rrr"


def optimiser_settings(settings: dict) -> OptimiserSettings:
    polish = settings["opt_polish_iterations"]
    return OptimiserSettings(maxiter=settings["opt_generations"], population=settings["opt_population"],
                             seed=settings["opt_seed"], polish=polish > 0, polish_maxiter=max(polish, 1))


def describe_vertices(alphas) -> str:
    return "alpha(vertices 1,2,3,4,1) = (" + ", ".join(f"{math.degrees(a):.3f}" for a in alphas) + ") deg"


def describe_point(case: str, x) -> str:
    """The optimiser's variables of a case in readable units (k, angles in degrees)."""
    optimise = TABLE4_CASES[case].optimise
    if "vertex_alphas" in optimise:
        return describe_vertices(x)
    names = [v for v in ("k", "alpha_1a") if v in optimise]
    return ", ".join(f"k = {v:.6f}" if n == "k" else f"alpha_1A = {math.degrees(v):.4f} deg" for n, v in zip(names, x))


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds // 60 % 60:02d}m"
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


class OptimiserProgress:
    """The optimisation's progress on stderr: a word before it starts, then a line at most every LINE_EVERY_S
    (whether on a terminal or a pipe) with the time left if DE runs all its generations."""

    LINE_EVERY_S = 3.0

    def __init__(self, stream=None):
        self.stream = stream
        self.last_line = -math.inf

    def say(self, text: str) -> None:
        print(text, file=self.stream or sys.stderr, flush=True)

    def __call__(self, update: OptimisationProgress) -> None:
        where = describe_point(update.case, update.best_x)
        if update.stage == "cached":
            self.say(f"rrr {update.case}: optimum from the cache: {where}, cost {update.best_cost:.4f} N m")
        elif update.stage == "start":
            self.say(f"rrr {update.case}: optimising {' and '.join(TABLE4_CASES[update.case].optimise)}: DE, at most "
                     f"{update.generations} generations, then SLSQP (a minute or more; Ctrl-C stops between "
                     f"generations)")
        elif update.stage == "de":
            now = time.monotonic()
            if now - self.last_line < self.LINE_EVERY_S and update.iteration < update.generations:
                return
            self.last_line = now
            left = update.elapsed_s / update.iteration * (update.generations - update.iteration)
            self.say(f"rrr {update.case}: DE generation {update.iteration}/{update.generations}: best cost "
                     f"{update.best_cost:.4f} N m at {where} ({update.elapsed_s:.1f} s, ETA at most "
                     f"{_duration(left)} + SLSQP)")
        else:
            self.say(f"rrr {update.case}: {'SLSQP from' if update.stage == 'slsqp' else 'optimum'} {where}, "
                     f"cost {update.best_cost:.4f} N m ({update.elapsed_s:.1f} s)")


def case_name(value) -> str:
    """The case as Table 4 names it: `--set case=3` arrives as the integer 3."""
    return check(CASE, str(value) if isinstance(value, int) and not isinstance(value, bool) else value)


def _checked_overrides(case: str, settings: dict, params) -> tuple[float | None, float | None]:
    """The user's k and α_1A (None: the case's), checked against what the case fixes and what the arm reaches."""
    spec = TABLE4_CASES[case]
    k, alpha = settings.get("k"), settings.get("alpha_1a_deg")
    if k is not None:
        k = check(K, k)
        if spec.method not in LOCAL_METHODS or "k" in spec.optimise:
            why = "optimises k" if "k" in spec.optimise else "has no gravity weight (non-local method)"
            raise ParameterError("k", k, f"null (case {case} {why})")
    if alpha is not None:
        alpha = check(ALPHA_1A_DEG, alpha)
        if "alpha_1a" in spec.optimise or "vertex_alphas" in spec.optimise:
            raise ParameterError("alpha_1a_deg", alpha, f"null (case {case} optimises the orientation)")
        x1, y1 = SQUARE_VERTICES[0]
        lo, hi = (math.degrees(v) for v in orientation_range(x1, y1, params))
        if not lo <= alpha <= hi:
            raise ParameterError("alpha_1a_deg", alpha, f"a reachable initial orientation: [{lo:.3f}, {hi:.3f}] "
                                                        f"deg at vertex 1 ({x1}, {y1}) m")
    return k, alpha


def _planning_settings(settings: dict) -> dict:
    """The settings the planner shares with the reference node, checked against its schema."""
    return {p.name: check(p, settings.get(p.name, p.default)) for p in RRR_REFERENCE_PARAMETERS
            if p.name in PLANNING_SETTINGS or p in RRR_MODEL_PARAMETERS}


def plan_case(settings: dict, progress=None) -> CaseResult:
    """The Table 4 case of the settings, its open choices settled (optimised or from the cache).

    progress: default OptimiserProgress() on stderr. SIGINT or SIGTERM stops the optimisation between two
    generations: Interrupted (exit 130), nothing of it cached."""
    case = case_name(settings["case"])
    optimiser = {p.name: check(p, settings.get(p.name, p.default)) for p in OPTIMISER}
    planning = _planning_settings(settings)
    params = model_from_config(planning, planning["mass_matrix"])
    k, alpha = _checked_overrides(case, settings, params)
    steps = planning["duration"] / planning["Ts"]
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise ParameterError("duration", planning["duration"], f"a multiple of Ts = {planning['Ts']:g} s")
    try:
        with StopOnSignal() as stop:
            result = run_case(case, params, settings=optimiser_settings(optimiser), alpha_1a_deg=alpha, k=k,
                              cache_dir=cache_dir() if TABLE4_CASES[case].optimise else None,
                              progress=progress or OptimiserProgress(), dt=planning["Ts"],
                              duration=planning["duration"], should_stop=stop.requested)
    except OptimisationInterrupted as err:
        raise Interrupted(f"rrr {err}: not cached, no process started (the optima already in {cache_dir()} are "
                          f"kept); the same command starts this optimisation again") from err
    if not np.all(np.isfinite(result.trajectory.tau)):
        raise ParameterError("alpha_1a_deg", alpha, "an orientation whose path stays in the workspace")
    return result


def describe_result(result: CaseResult) -> str:
    if result.vertex_alphas is not None:
        return describe_vertices(result.vertex_alphas)
    return f"k = {result.k:.6f}, alpha_1A = {math.degrees(result.alpha_1a):.4f} deg"


def _pick(schema, settings: dict) -> dict:
    names = {p.name for p in schema} - STACK_SET
    return {k: v for k, v in settings.items() if k in names}


def rrr_nodes(settings: dict) -> list:
    """The nodes of an rrr run. Any parameter of a node may be set (it goes to every node that declares it, the
    arm's model to planner, controller and sim alike) except those the stack derives from the case (STACK_SET)."""
    s = dict(settings)
    schemas = node_schemas()
    known = {p.name for p in STACK_SETTINGS} | ({p.name for _, schema in schemas for p in schema} - STACK_SET)
    unused = sorted(set(s) - known)
    if unused:
        raise ParameterError(unused[0], s[unused[0]], "a setting of the rrr stack: " + ", ".join(sorted(known)))
    require_ideal_drive("rrr", s)
    result = plan_case(s)
    planning = _planning_settings(s)
    print(f"rrr {result.name}: {result.case.method}, {describe_result(result)}"
          + (" (optimised)" if result.case.optimise else "")
          + f"; planned E = {result.E:.4f} N m, max|tau| = {np.round(result.tau_max, 2).tolist()} N m "
          f"({planning['mass_matrix']} mass matrix)", file=sys.stderr, flush=True)

    params = {name: _pick(schema, s) for name, schema in schemas}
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
    package = {"rrr_reference": "arm_control", "rrr_controller": "arm_control", "current_driver": "arm_motor_drive",
               "sim": "arm_sim"}
    return [NodeSpec(package[name], name, name, params[name], schema) for name, schema in schemas]


def rrr_twin(nodes: list[NodeSpec]):
    """The stack's loop without middleware: the nodes' core objects, from their parameters, in lockstep order."""
    from arm_control.rrr.computed_torque import controller_from_config
    from arm_control.rrr.planning import trajectory_from_config
    from arm_motor_drive.driver import driver_from_config
    from arm_sim.divergence import DivergenceCheck
    from arm_sim.rrr.plant import plant_from_config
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

    run = run_lockstep(plant_from_config(sim), step_law, sim["Ts"], sim["duration"],
                       DivergenceCheck(sim["divergence_limit"]))
    run.extra["trajectory"] = trajectory
    return run


SYSTEM = System(
    name="rrr",
    description="3-DOF planar redundant arm on a square path: redundancy resolved locally or globally (Table 4)",
    joint_names=JOINT_NAMES,
    plant="arm_sim.rrr.plant:plant_from_config",
    sim_parameters="arm_sim.rrr.plant:RRR_SIM_PARAMETERS",
    nodes="arm_bringup.systems.rrr:rrr_nodes",
    twin="arm_bringup.systems.rrr:rrr_twin",
    report="arm_analysis.rrr.report",
    geometry="arm_models.rrr.geometry:geometry",
    scenarios="arm_bringup",
    sweeps={"rrr-table4": "arm_analysis.rrr.report:SWEEP"},
    conformance=Conformance("rrr-square", {"case": "1a", "duration": 0.2}, {"Ts": 0.005}),
)
