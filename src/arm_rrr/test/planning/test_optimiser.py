"""arm_rrr.planning.optimiser: DE then SLSQP on costs whose minimum is known, the evaluations counted, the progress
told stage by stage, and a stop request honoured between generations and iterations."""
import math

import numpy as np
import pytest

from arm_rrr.planning.objectives import INFEASIBLE_COST
from arm_rrr.planning.optimiser import (DEFAULT_POPULATION, OptimisationInterrupted, OptimiserSettings,
                                        minimise)

CENTRE = np.array([0.3, -0.2])
BOUNDS = [(-1.0, 1.0), (-1.0, 1.0)]


class Bowl:
    """f(x) = |x − CENTRE|² on points (S, 2), counting the points it evaluates."""

    def __init__(self):
        self.points = 0

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        assert x.ndim == 2 and x.shape[1] == 2
        self.points += len(x)
        return np.sum((x - CENTRE) ** 2, axis=1)


def test_the_defaults_are_40_generations_of_about_60_members_then_30_slsqp_iterations():
    s = OptimiserSettings()
    assert (s.maxiter, s.popsize, s.population, s.strategy, s.seed, s.tol, s.polish, s.polish_maxiter) == \
        (40, None, 60, "rand1bin", 0, 1e-3, True, 30)
    assert DEFAULT_POPULATION == 60


@pytest.mark.parametrize("population, n_vars, popsize", [(60, 1, 60), (60, 2, 30), (60, 5, 12), (61, 5, 13),
                                                          (3, 5, 2)])
def test_popsize_gives_about_population_members_and_at_least_two_per_variable(population, n_vars, popsize):
    assert OptimiserSettings(population=population).popsize_for(n_vars) == popsize
    assert OptimiserSettings(popsize=7, population=population).popsize_for(n_vars) == 7


def test_de_then_slsqp_find_the_bottom_of_a_bowl_and_count_every_evaluation():
    cost = Bowl()
    x, value, nfev = minimise(cost, BOUNDS, OptimiserSettings(maxiter=5, popsize=5), "bowl")
    assert np.allclose(x, CENTRE, atol=1e-6) and value == pytest.approx(0.0, abs=1e-10)
    assert nfev == cost.points and nfev > 0


def test_the_progress_is_told_at_the_start_each_generation_the_polish_and_the_end():
    seen = []
    x, value, _ = minimise(Bowl(), BOUNDS, OptimiserSettings(maxiter=3, popsize=5, tol=0.0), "bowl", seen.append)
    assert [u.stage for u in seen] == ["start", "de", "de", "de", "slsqp", "done"]
    assert [u.iteration for u in seen] == [0, 1, 2, 3, 0, 3]
    assert all(u.case == "bowl" and u.generations == 3 for u in seen)
    assert seen[0].best_x == () and math.isnan(seen[0].best_cost)
    assert seen[-1].best_x == tuple(x) and seen[-1].best_cost == value
    assert seen[-2].best_cost == seen[-3].best_cost          # SLSQP starts from DE's best point
    assert seen[-2].best_x == seen[-3].best_x
    assert all(isinstance(v, float) for u in seen for v in u.best_x)
    elapsed = [u.elapsed_s for u in seen]
    assert elapsed == sorted(elapsed) and elapsed[0] >= 0.0


def test_without_the_polish_the_result_is_des_best_point():
    seen = []
    x, value, nfev = minimise(Bowl(), BOUNDS, OptimiserSettings(maxiter=2, popsize=5, tol=0.0, polish=False),
                              "bowl", seen.append)
    assert [u.stage for u in seen] == ["start", "de", "de", "done"]
    assert value == seen[2].best_cost and tuple(x) == seen[2].best_x and value > 1e-8
    assert nfev == 3 * 5 * 2    # the initial population and two generations of 5 × 2 members


def test_an_infeasible_best_point_is_not_polished():
    seen = []
    x, value, _ = minimise(lambda x: INFEASIBLE_COST + np.sum(np.asarray(x) ** 2, axis=1), BOUNDS,
                           OptimiserSettings(maxiter=1, popsize=5), "walls", seen.append)
    assert "slsqp" not in [u.stage for u in seen] and value >= INFEASIBLE_COST


def test_a_best_point_just_below_the_infeasible_cost_is_polished():
    seen = []
    minimise(lambda x: INFEASIBLE_COST - 1.0 + np.sum((np.asarray(x) - CENTRE) ** 2, axis=1), BOUNDS,
             OptimiserSettings(maxiter=1, popsize=5), "edge", seen.append)
    assert "slsqp" in [u.stage for u in seen]


def test_the_seed_makes_the_search_repeatable_and_another_seed_another_search():
    def trace(**kw):
        seen = []
        minimise(Bowl(), BOUNDS, OptimiserSettings(maxiter=3, popsize=5, tol=0.0, polish=False, **kw), "bowl",
                 seen.append)
        return [u.best_x for u in seen]
    assert trace(seed=4) == trace(seed=4)
    assert trace(seed=4) != trace(seed=5)
    assert trace(seed=4) != trace(seed=4, strategy="best1bin")


def test_des_tolerance_ends_the_search_once_the_population_has_converged():
    """scipy's test: the spread of the population's costs within tol × |their mean|."""
    def generations(tol):
        seen = []
        minimise(lambda x: 1.0 + np.sum(np.asarray(x) ** 2, axis=1), BOUNDS,
                 OptimiserSettings(maxiter=30, popsize=5, polish=False, tol=tol), "bowl", seen.append)
        return sum(u.stage == "de" for u in seen)
    assert generations(0.5) == 1
    assert 1 < generations(1e-3) < 30
    assert generations(0.0) == 30


def test_the_polish_steps_into_the_box_at_an_upper_bound():
    """The minimum sits on the upper bound and the cost is not defined beyond it: every finite difference must
    step inwards there, or the gradient is NaN."""
    def cost(x):
        x = np.asarray(x, dtype=float)
        if np.any(x > 1.0):
            return np.full(len(x), np.nan)
        return np.sum((x - 2.0) ** 2, axis=1)
    x, value, _ = minimise(cost, BOUNDS, OptimiserSettings(maxiter=2, popsize=5), "edge")
    assert np.allclose(x, [1.0, 1.0], atol=1e-6) and value == pytest.approx(2.0, abs=1e-6)


def test_a_stop_request_after_a_generation_raises_with_the_search_so_far():
    seen = []
    with pytest.raises(OptimisationInterrupted) as stopped:
        minimise(Bowl(), BOUNDS, OptimiserSettings(maxiter=50, popsize=5, tol=0.0), "bowl", seen.append,
                 should_stop=lambda: sum(u.stage == "de" for u in seen) >= 2)
    err = stopped.value
    assert (err.case, err.stage, err.iteration, err.generations) == ("bowl", "de", 2, 50)
    assert err.best_cost == seen[-1].best_cost and err.elapsed_s >= seen[-1].elapsed_s
    assert str(err) == (f"case bowl: optimisation stopped after DE generation 2 of at most 50 "
                        f"({err.elapsed_s:.1f} s, best cost so far {err.best_cost:.4f} N m)")


def test_a_stop_request_in_the_polish_raises_after_its_first_iteration():
    seen = []
    with pytest.raises(OptimisationInterrupted) as stopped:
        minimise(Bowl(), BOUNDS, OptimiserSettings(maxiter=1, popsize=5), "bowl", seen.append,
                 should_stop=lambda: seen[-1].stage == "slsqp")
    err = stopped.value
    assert (err.stage, err.iteration, err.generations) == ("slsqp", 1, 1)
    assert err.best_cost == seen[-1].best_cost     # DE's best, where SLSQP started
    assert str(err).startswith("case bowl: optimisation stopped in SLSQP after iteration 1 (")


def test_slsqp_runs_at_most_its_iterations():
    iterations = []
    seen = []

    def count():
        if seen[-1].stage == "slsqp":
            iterations.append(1)
        return False
    minimise(lambda x: np.sum((np.asarray(x) - CENTRE) ** 4, axis=1), BOUNDS,
             OptimiserSettings(maxiter=1, popsize=5, polish_maxiter=2), "quartic", seen.append, should_stop=count)
    assert len(iterations) <= 2
