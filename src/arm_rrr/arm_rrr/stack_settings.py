"""The rrr stack's own settings (the Table 4 case, overrides of its k and α_1A, the optimiser's budget), checked,
and the case they plan before any process starts.

A case that optimises runs DE + SLSQP here (``arm_rrr.planning.case_runner.run_case``, progress on stderr),
cached by its inputs in $ARM_CACHE_DIR or bags/.cache/rrr. A bad or unreachable setting raises ParameterError
(exit 2); SIGINT or SIGTERM stops the optimisation between two generations (exit 130).
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from arm_common.errors import Interrupted
from arm_common.parameters import Param, ParameterError, check
from arm_common.paths import bags_dir
from arm_common.stop_request import StopOnSignal
from arm_rrr.control_parameters import RRR_REFERENCE_PARAMETERS
from arm_rrr.model import orientation_range
from arm_rrr.parameters import RRR_MODEL_PARAMETERS, model_from_config
from arm_rrr.planning.case_runner import CaseResult, run_case
from arm_rrr.planning.optimiser import OptimisationInterrupted, OptimiserSettings
from arm_rrr.planning.redundancy_resolution import LOCAL_METHODS
from arm_rrr.planning.square_task import SQUARE_VERTICES
from arm_rrr.planning.table4_cases import TABLE4_CASES
from arm_rrr.progress_printer import ProgressPrinter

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


def cache_dir() -> Path:
    """$ARM_CACHE_DIR, else bags/.cache/rrr of the repository (the bags directory `arm` writes to)."""
    if os.environ.get("ARM_CACHE_DIR"):
        return Path(os.environ["ARM_CACHE_DIR"])
    return bags_dir() / ".cache" / "rrr"


def optimiser_settings(settings: dict) -> OptimiserSettings:
    """The optimiser of the `opt_*` settings (0 polish iterations: no SLSQP)."""
    polish = settings["opt_polish_iterations"]
    return OptimiserSettings(maxiter=settings["opt_generations"], population=settings["opt_population"],
                             seed=settings["opt_seed"], polish=polish > 0, polish_maxiter=max(polish, 1))


def case_name(value) -> str:
    """The case as Table 4 names it: `--set case=3` arrives as the integer 3."""
    return check(CASE, str(value) if isinstance(value, int) and not isinstance(value, bool) else value)


def checked_overrides(case: str, settings: dict, params) -> tuple[float | None, float | None]:
    """The user's k and α_1A [deg] (None: the case's), checked against what the case fixes and what the arm
    reaches."""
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


def planning_settings(settings: dict) -> dict:
    """The settings the planner shares with the reference node (the arm, mass_matrix, Ts, duration), checked
    against its schema."""
    return {p.name: check(p, settings.get(p.name, p.default)) for p in RRR_REFERENCE_PARAMETERS
            if p.name in PLANNING_SETTINGS or p in RRR_MODEL_PARAMETERS}


def check_duration(planning: dict) -> None:
    """ParameterError unless the planned duration is a whole number of steps Ts."""
    steps = planning["duration"] / planning["Ts"]
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise ParameterError("duration", planning["duration"], f"a multiple of Ts = {planning['Ts']:g} s")


def plan_case(settings: dict, progress=None) -> CaseResult:
    """The Table 4 case of the settings, its open choices settled (optimised or from the cache).

    progress: default ProgressPrinter() on stderr. SIGINT or SIGTERM stops the optimisation between two
    generations: Interrupted (exit 130), nothing of it cached."""
    case = case_name(settings["case"])
    optimiser = {p.name: check(p, settings.get(p.name, p.default)) for p in OPTIMISER}
    planning = planning_settings(settings)
    params = model_from_config(planning, planning["mass_matrix"])
    k, alpha = checked_overrides(case, settings, params)
    check_duration(planning)
    try:
        with StopOnSignal() as stop:
            result = run_case(case, params, settings=optimiser_settings(optimiser), alpha_1a_deg=alpha, k=k,
                              cache_dir=cache_dir() if TABLE4_CASES[case].optimise else None,
                              progress=progress or ProgressPrinter(), dt=planning["Ts"],
                              duration=planning["duration"], should_stop=stop.requested)
    except OptimisationInterrupted as err:
        raise Interrupted(f"rrr {err}: not cached, no process started (the optima already in {cache_dir()} are "
                          f"kept); the same command starts this optimisation again") from err
    if not np.all(np.isfinite(result.trajectory.tau)):
        raise ParameterError("alpha_1a_deg", alpha, "an orientation whose path stays in the workspace")
    return result
