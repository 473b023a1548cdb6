"""One case of Table 4 run from its definition to its trajectory, optimising what the case optimises.

A case that fixes everything is one rollout. A case that optimises (k, α_1A, or the five vertex orientations)
runs the optimiser (``arm_rrr.planning.optimiser``) on its objective (``arm_rrr.planning.objectives``) over the
bounds k ∈ [0, 1], α ∈ [−π, π], reads or stores the optimum in a cache (``arm_rrr.planning.optimum_cache``) and
plans the trajectory at it (``arm_rrr.planning.planner``).
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Callable, Optional

import numpy as np

from arm_rrr.model import DEFAULT_PARAMS, RrrParams, inverse_kinematics
from arm_rrr.planning import optimum_cache
from arm_rrr.planning.objectives import INFEASIBLE_COST, local_objective, square_objective
from arm_rrr.planning.optimiser import OptimisationProgress, OptimiserSettings, minimise
from arm_rrr.planning.planner import simulate_local, simulate_square
from arm_rrr.planning.redundancy_resolution import LOCAL_METHODS
from arm_rrr.planning.square_task import DT, PATH_DURATION, SQUARE_VERTICES
from arm_rrr.planning.table4_cases import TABLE4_CASES, Table4Case, case5_vertex_alphas
from arm_rrr.planning.trajectory import PlannedTrajectory


@dataclass(frozen=True)
class CaseResult:
    """A Table 4 case run: its trajectory and metrics; the optimised variables when the case optimises."""

    name: str
    case: Table4Case
    trajectory: PlannedTrajectory
    k: Optional[float]
    alpha_1a: Optional[float]  # [rad]
    vertex_alphas: Optional[tuple]  # [rad], square cases
    objective: Optional[float]  # optimised cost (None when nothing is optimised)
    n_evaluations: int
    wall_s: float
    from_cache: bool

    @property
    def E(self) -> float:
        return self.trajectory.E

    @property
    def tau_max(self) -> np.ndarray:
        return self.trajectory.tau_max


@dataclass(frozen=True)
class _Inputs:
    """A case's inputs once checked: its row, the fixed k and α_1A [deg] (None: optimised or not applicable)."""

    name: str
    case: Table4Case
    k: Optional[float]
    alpha_deg: Optional[float]
    params: RrrParams
    dt: float
    duration: float

    @property
    def is_local(self) -> bool:
        return self.case.method in LOCAL_METHODS


def _checked_inputs(name, params, k, alpha_1a_deg, dt, duration) -> _Inputs:
    """The case's fixed values with the overrides; ValueError for an override of what the case optimises,
    an unreachable α_1A (naming the reachable range) or k outside [0, 1]."""
    if name not in TABLE4_CASES:
        raise ValueError(f"unknown case {name!r}; known: {sorted(TABLE4_CASES)}")
    case = TABLE4_CASES[name]
    if k is not None and (case.method not in LOCAL_METHODS or "k" in case.optimise):
        raise ValueError(f"case {name} has no fixed k to override")
    if alpha_1a_deg is not None and ("alpha_1a" in case.optimise or "vertex_alphas" in case.optimise):
        raise ValueError(f"case {name} optimises the orientation; alpha_1a_deg cannot be given")
    alpha_deg = case.alpha_1a_deg if alpha_1a_deg is None else float(alpha_1a_deg)
    k_fixed = case.k if k is None else float(k)
    if alpha_deg is not None and "alpha_1a" not in case.optimise:
        x1, y1 = SQUARE_VERTICES[0]
        inverse_kinematics(x1, y1, math.radians(alpha_deg), params)  # raises with the reachable range
    if k_fixed is not None and not 0.0 <= k_fixed <= 1.0:
        raise ValueError(f"k must lie in [0, 1], got {k_fixed}")
    return _Inputs(name, case, k_fixed, alpha_deg, params, dt, duration)


class _SearchSpace:
    """What a case optimises: the bounds of its variables, their cost, and the case's inputs at a point."""

    def __init__(self, inputs: _Inputs):
        self.inputs = inputs
        if inputs.is_local:
            self.names = [v for v in ("k", "alpha_1a") if v in inputs.case.optimise]
            self.bounds = [(0.0, 1.0) if v == "k" else (-math.pi, math.pi) for v in self.names]
        else:
            self.names, self.bounds = [], [(-math.pi, math.pi)] * 5   # the five vertex orientations

    def local_values(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(k, α_1A [rad]) of points x (S, n), the fixed value where the case does not optimise it."""
        x = np.atleast_2d(x)
        k = x[:, self.names.index("k")] if "k" in self.names else np.full(len(x), self.inputs.k)
        alpha = (x[:, self.names.index("alpha_1a")] if "alpha_1a" in self.names
                 else np.full(len(x), math.radians(self.inputs.alpha_deg)))
        return k, alpha

    def cost(self, x) -> np.ndarray:
        i = self.inputs
        if i.is_local:
            return local_objective(i.case.method, *self.local_values(x), i.params, dt=i.dt, duration=i.duration)
        return square_objective(i.case.method, x, i.params, dt=i.dt, duration=i.duration)


def _cache_key(i: _Inputs, settings: OptimiserSettings) -> str:
    return optimum_cache.cache_key({"case": i.name, "table": list(i.case), "alpha_1a_deg": i.alpha_deg, "k": i.k,
                                    "params": asdict(i.params), "settings": asdict(settings), "dt": i.dt,
                                    "duration": i.duration})


def _optimum(space: _SearchSpace, settings, cache_dir, progress, should_stop, start: float):
    """(x, cost, evaluations, from_cache, wall [s]): the cached optimum, else a new search, stored."""
    name = space.inputs.name
    key = _cache_key(space.inputs, settings)
    record = optimum_cache.load(cache_dir, key)
    if record is not None:
        best_x, best_cost = np.asarray(record["x"], dtype=float), float(record["cost"])
        if progress is not None:
            progress(OptimisationProgress(name, "cached", 0, tuple(best_x.tolist()), best_cost, 0.0))
        return best_x, best_cost, 0, True, time.perf_counter() - start
    best_x, best_cost, nfev = minimise(space.cost, space.bounds, settings, name, progress, should_stop)
    wall = time.perf_counter() - start
    optimum_cache.store(cache_dir, key, {"x": best_x.tolist(), "cost": best_cost, "nfev": nfev, "wall_s": wall,
                                         "case": name})
    return best_x, best_cost, nfev, False, wall


def _result(i: _Inputs, k, alpha_1a, vertex_alphas, **record) -> CaseResult:
    """The case's trajectory at its settled inputs (k, α_1A [rad] for a local case, else the vertex
    orientations [rad]) and the run's record (objective, n_evaluations, wall_s, from_cache)."""
    if i.is_local:
        trajectory = simulate_local(i.case.method, k, alpha_1a, i.params, dt=i.dt, duration=i.duration)
        return CaseResult(i.name, i.case, trajectory, k, alpha_1a, None, **record)
    trajectory = simulate_square(vertex_alphas, i.params, dt=i.dt, duration=i.duration)
    return CaseResult(i.name, i.case, trajectory, None, float(vertex_alphas[0]), tuple(vertex_alphas.tolist()),
                      **record)


def run_case(name: str, params: RrrParams = DEFAULT_PARAMS, *, settings: OptimiserSettings = OptimiserSettings(),
             alpha_1a_deg: Optional[float] = None, k: Optional[float] = None, cache_dir=None,
             progress: Optional[Callable[[OptimisationProgress], None]] = None, dt: float = DT,
             duration: float = PATH_DURATION, should_stop: Optional[Callable[[], bool]] = None) -> CaseResult:
    """Run one Table 4 case (``TABLE4_CASES``), optimising what the case optimises.

    ``alpha_1a_deg`` / ``k`` override the table's fixed values (a user-given unreachable α_1A raises ValueError
    naming the reachable range; overriding what the case optimises is a ValueError too). ``cache_dir``: directory
    of the optimum cache (``optimum_cache.CACHE_FILE``; default None: no cache). ``progress``: called with an
    ``OptimisationProgress`` per DE generation, at the SLSQP start and at the end (or once, "cached").
    ``should_stop``: asked between generations; True raises ``OptimisationInterrupted`` and caches nothing.
    RuntimeError when the optimiser finds no feasible point.
    """
    i = _checked_inputs(name, params, k, alpha_1a_deg, dt, duration)
    start = time.perf_counter()
    if not i.case.optimise:
        alpha = math.radians(i.alpha_deg)
        vertex_alphas = None if i.is_local else case5_vertex_alphas(alpha)
        return _result(i, i.k, alpha, vertex_alphas, objective=None, n_evaluations=1,
                       wall_s=time.perf_counter() - start, from_cache=False)
    space = _SearchSpace(i)
    best_x, best_cost, nfev, from_cache, wall = _optimum(space, settings, cache_dir, progress, should_stop, start)
    if best_cost >= INFEASIBLE_COST:
        raise RuntimeError(f"case {name}: the optimiser found no feasible point (best cost {best_cost:g})")
    record = {"objective": best_cost, "n_evaluations": nfev, "wall_s": wall, "from_cache": from_cache}
    if i.is_local:
        k_values, a_values = space.local_values(best_x)
        return _result(i, float(k_values[0]), float(a_values[0]), None, **record)
    return _result(i, None, None, best_x, **record)
