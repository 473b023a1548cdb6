"""arm_rrr.planning.case_runner: the visible rows of Table 4 reproduced with the appendix's inertia, a case's
overrides checked, and an optimising case's optimum cached."""
import json
import math

import numpy as np
import pytest

from arm_rrr.model import RrrParams
from arm_rrr.planning import case_runner
from arm_rrr.planning.case_runner import run_case
from arm_rrr.planning.objectives import INFEASIBLE_COST, local_objective, square_objective
from arm_rrr.planning.optimiser import OptimiserSettings
from arm_rrr.planning.optimum_cache import CACHE_FILE
from arm_rrr.planning.planner import simulate_local, simulate_square
from arm_rrr.planning.table4_cases import TABLE4_CASES, TABLE4_PUBLISHED, case5_vertex_alphas
from arm_rrr.planning.torque_metrics import weighted_torque_metric

TEXTBOOK = RrrParams()
PUBLISHED = RrrParams(mass_matrix="published")


@pytest.fixture(scope="module")
def published_runs():
    return {name: run_case(name, PUBLISHED) for name in ("1a", "2a", "5a")}


@pytest.fixture(scope="module")
def textbook_1a():
    return run_case("1a", TEXTBOOK)


def test_user_given_unreachable_alpha_raises_with_the_range():
    with pytest.raises(ValueError, match=r"-24\.295, 114\.295"):
        run_case("1a", PUBLISHED, alpha_1a_deg=-30.0)
    with pytest.raises(ValueError, match="unknown case"):
        run_case("6a")
    with pytest.raises(ValueError, match="optimises the orientation"):
        run_case("1h", alpha_1a_deg=10.0)
    with pytest.raises(ValueError, match="no fixed k"):
        run_case("1b", k=0.5)


def test_a_fixed_local_case_is_one_rollout_of_its_row():
    result = run_case("1c", TEXTBOOK, duration=0.05)
    direct = simulate_local("local_weighted", 0.0, math.radians(15.0), TEXTBOOK, duration=0.05)
    assert np.array_equal(result.trajectory.tau, direct.tau)
    assert (result.name, result.k, result.alpha_1a, result.vertex_alphas, result.objective) == \
        ("1c", 0.0, math.radians(15.0), None, None)
    assert (result.n_evaluations, result.from_cache) == (1, False) and result.wall_s >= 0.0
    assert result.E == direct.E and np.array_equal(result.tau_max, direct.tau_max)
    assert result.case is TABLE4_CASES["1c"]


def test_a_fixed_square_case_prescribes_case_5s_orientations():
    result = run_case("5b", TEXTBOOK, dt=2e-3, duration=0.05)
    alphas = case5_vertex_alphas(math.radians(15.0))
    assert np.array_equal(result.trajectory.tau, simulate_square(alphas, TEXTBOOK, dt=2e-3, duration=0.05).tau)
    assert result.k is None and result.alpha_1a == math.radians(15.0)
    assert result.vertex_alphas == tuple(alphas.tolist()) and isinstance(result.vertex_alphas, tuple)


def test_the_overrides_replace_what_the_case_fixes():
    result = run_case("2c", TEXTBOOK, k=0.4, alpha_1a_deg=10, duration=0.05)
    direct = simulate_local("local_unweighted", 0.4, math.radians(10.0), TEXTBOOK, duration=0.05)
    assert np.array_equal(result.trajectory.tau, direct.tau) and (result.k, result.alpha_1a) == (0.4, math.radians(10))
    assert run_case("5a", TEXTBOOK, alpha_1a_deg=20.0, duration=0.05).vertex_alphas[0] == math.radians(20.0)


@pytest.mark.parametrize("name, overrides, message", [
    ("6a", {}, r"^unknown case '6a'; known: \['1a', '1b', "),
    ("1b", {"k": 0.5}, r"^case 1b has no fixed k to override$"),
    ("5a", {"k": 0.5}, r"^case 5a has no fixed k to override$"),
    ("1g", {"alpha_1a_deg": 5.0}, r"^case 1g optimises the orientation; alpha_1a_deg cannot be given$"),
    ("3", {"alpha_1a_deg": 5.0}, r"^case 3 optimises the orientation; alpha_1a_deg cannot be given$"),
    ("1a", {"k": 1.5}, r"^k must lie in \[0, 1\], got 1\.5$"),
    ("1a", {"k": -0.5}, r"^k must lie in \[0, 1\], got -0\.5$"),
    ("5a", {"alpha_1a_deg": 120.0}, r"114\.295\] deg$"),
])
def test_an_override_the_case_cannot_take_is_refused(name, overrides, message):
    with pytest.raises(ValueError, match=message):
        run_case(name, TEXTBOOK, duration=0.05, **overrides)


def test_the_search_space_of_each_kind_of_case():
    """k ∈ [0, 1], every orientation in [−π, π]; what the case does not vary keeps its fixed value."""
    def space(name):
        return case_runner._SearchSpace(case_runner._checked_inputs(name, TEXTBOOK, None, None, 1e-3, 0.05))
    assert (space("1b").names, space("1b").bounds) == (["k"], [(0.0, 1.0)])
    assert (space("2g").names, space("2g").bounds) == (["alpha_1a"], [(-math.pi, math.pi)])
    assert (space("1h").names, space("1h").bounds) == (["k", "alpha_1a"], [(0.0, 1.0), (-math.pi, math.pi)])
    assert (space("4").names, space("4").bounds) == ([], [(-math.pi, math.pi)] * 5)
    k, alpha = space("1b").local_values(np.array([[0.25], [0.75]]))
    assert k.tolist() == [0.25, 0.75] and alpha.tolist() == [0.0, 0.0]
    k, alpha = space("2g").local_values([0.5])
    assert k.tolist() == [0.0] and alpha.tolist() == [0.5]
    k, alpha = space("1h").local_values([[0.25, 0.5]])
    assert (k.tolist(), alpha.tolist()) == ([0.25], [0.5])
    np.testing.assert_array_equal(space("1h").cost([[0.25, 0.5]]),
                                  local_objective("local_weighted", [0.25], [0.5], TEXTBOOK, duration=0.05))
    alphas = case5_vertex_alphas(0.1)[None, :]
    np.testing.assert_array_equal(space("3").cost(alphas), square_objective("global_weighted", alphas, TEXTBOOK,
                                                                           duration=0.05))


TINY = OptimiserSettings(maxiter=1, popsize=2, polish=False)


@pytest.mark.parametrize("name, varies", [("1b", ("k",)), ("2g", ("alpha_1a",)), ("1h", ("k", "alpha_1a"))])
def test_an_optimising_local_case_varies_what_it_optimises_within_its_bounds(name, varies, tmp_path):
    seen = []
    result = run_case(name, PUBLISHED, settings=TINY, duration=0.05, progress=seen.append, cache_dir=tmp_path)
    assert len(seen[-1].best_x) == len(varies)
    assert 0.0 <= result.k <= 1.0 and -math.pi <= result.alpha_1a <= math.pi
    fixed = TABLE4_CASES[name]
    if "k" not in varies:
        assert result.k == fixed.k
    if "alpha_1a" not in varies:
        assert result.alpha_1a == math.radians(fixed.alpha_1a_deg)
    assert result.objective == pytest.approx(result.E, rel=1e-12) and result.vertex_alphas is None
    assert result.n_evaluations == 10    # scipy's smallest population (5), then one generation of it


@pytest.mark.parametrize("name", ["3", "4"])
def test_an_optimising_square_case_settles_five_vertex_orientations(name):
    result = run_case(name, PUBLISHED, settings=OptimiserSettings(maxiter=1, popsize=2), duration=0.05)
    assert len(result.vertex_alphas) == 5 and all(-math.pi <= a <= math.pi for a in result.vertex_alphas)
    assert result.alpha_1a == result.vertex_alphas[0] and result.k is None
    tr = result.trajectory
    expected = weighted_torque_metric(tr.q, tr.tau, PUBLISHED) if name == "3" else tr.E
    assert result.objective == pytest.approx(expected, rel=1e-12)


def test_no_feasible_point_is_an_error():
    """Links too short for the square: every orientation path leaves the workspace."""
    with pytest.raises(RuntimeError, match=r"^case 4: the optimiser found no feasible point "
                                           r"\(best cost \d+(\.\d+)?\)$"):
        run_case("4", RrrParams(lengths=(0.5, 0.5, 0.5)), settings=TINY, duration=0.05)


def test_the_cache_keeps_the_optimum_with_its_search_and_hands_it_back(tmp_path):
    first = run_case("2g", PUBLISHED, settings=TINY, duration=0.05, cache_dir=tmp_path)
    (record,) = json.loads((tmp_path / CACHE_FILE).read_text()).values()
    assert record["x"] == [first.alpha_1a] and record["cost"] == first.objective and record["case"] == "2g"
    assert record["nfev"] == first.n_evaluations and record["wall_s"] == first.wall_s
    seen = []
    again = run_case("2g", PUBLISHED, settings=TINY, duration=0.05, cache_dir=tmp_path, progress=seen.append)
    assert (again.from_cache, again.n_evaluations, again.objective) == (True, 0, first.objective)
    assert np.array_equal(again.trajectory.tau, first.trajectory.tau)
    (update,) = seen
    assert (update.case, update.stage, update.iteration, update.best_x, update.best_cost) == \
        ("2g", "cached", 0, (first.alpha_1a,), first.objective)
    run_case("2g", PUBLISHED, settings=TINY, dt=2e-3, duration=0.05, cache_dir=tmp_path)
    run_case("2g", TEXTBOOK, settings=TINY, duration=0.05, cache_dir=tmp_path)
    run_case("1g", PUBLISHED, settings=TINY, duration=0.05, cache_dir=tmp_path)
    assert len(json.loads((tmp_path / CACHE_FILE).read_text())) == 4     # every input is in the key


def test_a_fixed_case_is_never_cached(tmp_path):
    run_case("1a", TEXTBOOK, duration=0.05, cache_dir=tmp_path)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["1a", "2a", "5a"])
def test_published_model_reproduces_table_4(published_runs, name):
    """With the appendix's M11, E and each max|τ_i| are within 0.5 % of the published row."""
    result = published_runs[name]
    measured = np.concatenate([[result.E], result.tau_max])
    assert np.allclose(measured, TABLE4_PUBLISHED[name], rtol=5e-3, atol=0.0), measured


def test_textbook_model_gives_50_88_for_1a(textbook_1a):
    assert textbook_1a.E == pytest.approx(50.88, abs=0.01)
    assert abs(textbook_1a.E / TABLE4_PUBLISHED["1a"][0] - 1) > 2e-3  # and so does not reproduce 51.03


def test_case_5a_is_the_case_5_profile(published_runs):
    direct = simulate_square(case5_vertex_alphas(0.0), PUBLISHED)
    assert np.allclose(direct.tau, published_runs["5a"].trajectory.tau)


def test_tiny_optimisation_smoke_with_cache(tmp_path):
    settings = OptimiserSettings(maxiter=2, popsize=4, polish_maxiter=2)
    updates = []
    result = run_case("1g", PUBLISHED, settings=settings, cache_dir=tmp_path, progress=updates.append,
                      duration=0.5)
    assert not result.from_cache and result.objective < INFEASIBLE_COST
    assert result.objective == pytest.approx(result.E, rel=1e-9)
    assert -math.pi <= result.alpha_1a <= math.pi and result.k == 0.0
    assert [u.stage for u in updates][:2] == ["start", "de"] and updates[-1].stage == "done"
    assert all(u.generations == 2 for u in updates)
    assert updates[-1].best_cost == pytest.approx(result.objective)
    assert min(u.best_cost for u in updates if u.stage == "de") >= result.objective - 1e-12
    table = json.loads((tmp_path / CACHE_FILE).read_text())
    assert len(table) == 1
    cached_updates = []
    again = run_case("1g", PUBLISHED, settings=settings, cache_dir=tmp_path, duration=0.5,
                     progress=cached_updates.append)
    assert [u.stage for u in cached_updates] == ["cached"]
    assert again.from_cache and again.alpha_1a == result.alpha_1a and again.E == result.E
    other = run_case("1g", PUBLISHED, settings=OptimiserSettings(maxiter=1, popsize=4, polish=False),
                     cache_dir=tmp_path, duration=0.5)
    assert not other.from_cache and len(json.loads((tmp_path / CACHE_FILE).read_text())) == 2
