"""The rrr optimiser: differential evolution (seeded, vectorised) then SLSQP from its best point.

The source (section 3; appendices H, I) uses MATLAB's ``ga`` then ``fmincon``/SQP. Here scipy's
``differential_evolution`` runs one batched rollout per generation (``vectorized=True``), then
``minimize(method="SLSQP")`` polishes with gradients by batched forward differences,

    ∂f/∂x_i ≈ (f(x + h_i e_i) − f(x)) / h_i,   h_i = ±10⁻⁶ max(1, |x_i|)  (the sign keeps x + h_i e_i in the box),

and the polished point is kept only if it is better (SLSQP may stop worse on a penalised edge). A progress
callback hears of every stage, and a stop request is honoured between two generations or SLSQP iterations.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, NamedTuple, Optional

import numpy as np

from arm_rrr.planning.objectives import INFEASIBLE_COST

DEFAULT_POPULATION = 60  # DE members per generation when OptimiserSettings.popsize is None


@dataclass(frozen=True)
class OptimiserSettings:
    """Differential evolution (seeded) then SLSQP.

    maxiter: DE generations; popsize: scipy's multiplier of the number of variables, None for about
    ``population`` members whatever the dimension (one batched rollout per generation costs ~0.4-0.9 s for
    20-150 members); strategy: DE strategy; tol: DE's relative convergence tolerance; polish_maxiter: SLSQP
    iterations. "rand1bin" rather than scipy's greedy "best1bin": the local cases' landscape is rugged and its
    best valley (α_1A within ~0.5° of the reachable bound −24.295°) is narrow; with 60 members best1bin often
    settled in another basin (case 1h: E ≈ 45 against ≈ 37-38), rand1bin found the valley for every seed tried.
    """

    maxiter: int = 40
    popsize: Optional[int] = None
    population: int = DEFAULT_POPULATION
    strategy: str = "rand1bin"
    seed: int = 0
    tol: float = 1e-3
    polish: bool = True
    polish_maxiter: int = 30

    def popsize_for(self, n_vars: int) -> int:
        """scipy's popsize for n_vars variables: about ``population`` members, at least 2 per variable."""
        if self.popsize is not None:
            return int(self.popsize)
        return max(2, math.ceil(self.population / n_vars))


class OptimisationProgress(NamedTuple):
    """What the progress callback receives: stage "start" (before DE's first generation), "de" (per
    generation), "slsqp" (start), "done", or "cached" (the optimum came from the cache). ``generations``: DE's
    most generations (it may converge sooner), for an estimate of the time left."""

    case: str
    stage: str
    iteration: int
    best_x: tuple
    best_cost: float
    elapsed_s: float
    generations: int = 0


class OptimisationInterrupted(Exception):
    """``should_stop`` answered True between two generations (or SLSQP iterations): nothing was cached."""

    def __init__(self, case: str, stage: str, iteration: int, generations: int, best_cost: float,
                 elapsed_s: float):
        where = (f"after DE generation {iteration} of at most {generations}" if stage == "de"
                 else f"in SLSQP after iteration {iteration}")
        super().__init__(f"case {case}: optimisation stopped {where} ({elapsed_s:.1f} s, best cost so far "
                         f"{best_cost:.4f} N m)")
        self.case, self.stage, self.iteration, self.generations = case, stage, iteration, generations
        self.best_cost, self.elapsed_s = best_cost, elapsed_s


class _Search:
    """One search's bookkeeping: the cost evaluations counted, the progress told, a stop request honoured."""

    def __init__(self, batched_cost, settings: OptimiserSettings, case_name: str, progress, should_stop):
        self.batched_cost, self.settings, self.case_name = batched_cost, settings, case_name
        self.progress, self.should_stop = progress, should_stop
        self.start = time.perf_counter()
        self.nfev = 0

    def cost(self, points) -> np.ndarray:
        """The costs of points (S, n_vars), counted."""
        values = self.batched_cost(points)
        self.nfev += values.size
        return values

    def report(self, stage: str, iteration: int, x, value) -> None:
        if self.progress is not None:
            self.progress(OptimisationProgress(self.case_name, stage, iteration, tuple(float(v) for v in x),
                                               float(value), time.perf_counter() - self.start,
                                               self.settings.maxiter))

    def stop_here(self, stage: str, iteration: int, value) -> None:
        if self.should_stop is not None and self.should_stop():
            raise OptimisationInterrupted(self.case_name, stage, iteration, self.settings.maxiter, float(value),
                                          time.perf_counter() - self.start)


def _differential_evolution(search: _Search, bounds) -> tuple[np.ndarray, float, int]:
    """DE's best point, its cost and the generations it ran."""
    # scipy.optimize (~0.4 s) where an optimisation runs, not in every process that lists the systems
    from scipy.optimize import differential_evolution
    settings, generations = search.settings, 0

    def on_generation(intermediate_result):
        nonlocal generations
        generations += 1
        search.report("de", generations, intermediate_result.x, intermediate_result.fun)
        search.stop_here("de", generations, intermediate_result.fun)

    de = differential_evolution(lambda columns: search.cost(np.asarray(columns, dtype=float).T), bounds,
                                maxiter=settings.maxiter, popsize=settings.popsize_for(len(bounds)),
                                strategy=settings.strategy, tol=settings.tol,
                                rng=np.random.default_rng(settings.seed), polish=False, vectorized=True,
                                updating="deferred", callback=on_generation)
    return np.asarray(de.x, dtype=float), float(de.fun), generations


def _polish(search: _Search, bounds, best_x: np.ndarray, best_cost: float) -> tuple[np.ndarray, float]:
    """SLSQP from DE's best point with forward-difference gradients (module docstring); the better point."""
    from scipy.optimize import minimize
    search.report("slsqp", 0, best_x, best_cost)
    lower, upper = (np.array([b[i] for b in bounds]) for i in (0, 1))
    iterations = 0

    def cost_and_gradient(x):
        # One batched rollout for f(x) and the n forward differences (steps pointing into the box).
        step = 1e-6 * np.maximum(1.0, np.abs(x))
        step = np.where(x + step > upper, -step, step)
        values = search.cost(np.vstack([x, x + np.diag(step)]))
        return values[0], (values[1:] - values[0]) / step

    def on_iteration(_x):
        nonlocal iterations
        iterations += 1
        search.stop_here("slsqp", iterations, best_cost)

    polished = minimize(cost_and_gradient, best_x, jac=True, method="SLSQP", bounds=bounds, callback=on_iteration,
                        options={"maxiter": search.settings.polish_maxiter, "ftol": 1e-9})
    polished_x = np.clip(np.asarray(polished.x, dtype=float), lower, upper)
    polished_cost = float(search.cost(polished_x[None, :])[0])
    return (polished_x, polished_cost) if polished_cost < best_cost else (best_x, best_cost)


def minimise(batched_cost: Callable[[np.ndarray], np.ndarray], bounds, settings: OptimiserSettings,
             case_name: str, progress=None, should_stop=None) -> tuple[np.ndarray, float, int]:
    """The best point of batched_cost (points (S, n) → costs (S,)) within bounds [(lo, hi), …]: (x, cost,
    evaluations).

    DE, then (if ``settings.polish`` and DE found a feasible point, cost < INFEASIBLE_COST) SLSQP. progress:
    called with an ``OptimisationProgress`` at the start, per DE generation, at SLSQP's start and at the end.
    should_stop(): asked after every DE generation and SLSQP iteration; True raises OptimisationInterrupted.
    """
    search = _Search(batched_cost, settings, case_name, progress, should_stop)
    search.report("start", 0, (), math.nan)
    best_x, best_cost, generations = _differential_evolution(search, bounds)
    if settings.polish and best_cost < INFEASIBLE_COST:
        best_x, best_cost = _polish(search, bounds, best_x, best_cost)
    search.report("done", generations, best_x, best_cost)
    return best_x, best_cost, search.nfev
