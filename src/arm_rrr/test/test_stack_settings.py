"""arm_rrr.stack_settings: the stack's own settings checked (naming the parameter and its range), the case they
plan, and an optimising case's optimum computed once and then read from the cache."""
import math
import os
import signal

import pytest

from arm_common import system
from arm_common.errors import EXIT_INTERRUPTED, Interrupted
from arm_common.parameters import ParameterError
from arm_rrr.model import RrrParams, orientation_range
from arm_rrr.planning.case_runner import run_case
from arm_rrr.planning.table4_cases import TABLE4_CASES
from arm_rrr.stack_settings import (STACK_SETTINGS, cache_dir, case_name, check_duration, checked_overrides,
                                    optimiser_settings, plan_case, planning_settings)
from arm_rrr.system import rrr_nodes

PUBLISHED = RrrParams(mass_matrix="published")


def by_name(nodes):
    return {n.name: n.params for n in nodes}


def test_yaml_integer_cases_are_table_4_names():
    assert case_name(3) == "3" and case_name("5a") == "5a"
    with pytest.raises(ParameterError):
        case_name(True)


def test_the_stacks_own_settings():
    """docs/rrr.md: case 1a; k and alpha_1a_deg null (the case's); the optimiser 40 generations of about 60
    members, 30 SLSQP iterations, seed 0."""
    p = {q.name: q for q in STACK_SETTINGS}
    assert list(p) == ["case", "k", "alpha_1a_deg", "opt_generations", "opt_population", "opt_polish_iterations",
                       "opt_seed"]
    assert p["case"].default == "1a" and p["case"].choices == tuple(TABLE4_CASES)
    assert (p["k"].min, p["k"].max, p["alpha_1a_deg"].unit, p["alpha_1a_deg"].min, p["alpha_1a_deg"].max) == \
        (0.0, 1.0, "deg", -180.0, 180.0)
    assert [p[n].default for n in ("opt_generations", "opt_population", "opt_polish_iterations", "opt_seed")] == \
        [40, 60, 30, 0]


def test_the_stacks_settings_are_as_docs_parameters_md_publishes_them(published):
    rows, as_published = published
    table = rows("rrr: settings")
    assert list(table) == [p.name for p in STACK_SETTINGS]
    for p in STACK_SETTINGS:
        assert as_published(p) == table[p.name], p.name


def test_the_cache_lives_in_arm_cache_dir_else_under_the_bags(monkeypatch, tmp_path):
    monkeypatch.setenv("ARM_CACHE_DIR", str(tmp_path / "mine"))
    assert cache_dir() == tmp_path / "mine"
    monkeypatch.setenv("ARM_CACHE_DIR", "")
    monkeypatch.setenv("ARM_BAGS_DIR", str(tmp_path / "bags"))
    assert cache_dir() == tmp_path / "bags" / ".cache" / "rrr"


def test_the_optimiser_settings_follow_the_opt_settings():
    s = optimiser_settings({"opt_generations": 7, "opt_population": 12, "opt_polish_iterations": 5, "opt_seed": 3})
    assert (s.maxiter, s.population, s.seed, s.polish, s.polish_maxiter) == (7, 12, 3, True, 5)
    s = optimiser_settings({"opt_generations": 7, "opt_population": 12, "opt_polish_iterations": 0, "opt_seed": 3})
    assert (s.polish, s.polish_maxiter) == (False, 1)
    assert s.popsize is None and s.strategy == "rand1bin"


def test_the_overrides_are_what_the_user_gave_checked():
    assert checked_overrides("1a", {}, RrrParams()) == (None, None)
    assert checked_overrides("1a", {"k": 0.3, "alpha_1a_deg": 10}, RrrParams()) == (0.3, 10.0)
    assert checked_overrides("2c", {"k": None, "alpha_1a_deg": None}, RrrParams()) == (None, None)
    lo = -24.295188                                   # the reachable bound at vertex 1, rounded inwards
    assert checked_overrides("1a", {"alpha_1a_deg": lo}, RrrParams())[1] == lo
    with pytest.raises(ParameterError, match=r"allowed a reachable initial orientation: \[-24\.295, 114\.295\] deg "
                                             r"at vertex 1 \(1\.5, 1\.5\) m$"):
        checked_overrides("1a", {"alpha_1a_deg": -24.2953}, RrrParams())
    with pytest.raises(ParameterError, match=r"'k' = 0\.5 is invalid: allowed null \(case 1h optimises k\)$"):
        checked_overrides("1h", {"k": 0.5}, RrrParams())
    with pytest.raises(ParameterError, match=r"allowed null \(case 3 has no gravity weight \(non-local method\)\)$"):
        checked_overrides("3", {"k": 0.5}, RrrParams())
    with pytest.raises(ParameterError, match=r"allowed null \(case 4 optimises the orientation\)$"):
        checked_overrides("4", {"alpha_1a_deg": 5.0}, RrrParams())


def test_the_reachable_range_is_the_arms_own():
    longer = RrrParams(lengths=(1.2, 1.2, 1.0))      # the wrist reaches 2.4 m: α ∈ [−48.5°, 138.5°] at vertex 1
    assert checked_overrides("1a", {"alpha_1a_deg": -40.0}, longer) == (None, -40.0)
    with pytest.raises(ParameterError):
        checked_overrides("1a", {"alpha_1a_deg": -40.0}, RrrParams())


def test_the_duration_is_a_whole_number_of_steps():
    check_duration({"duration": 0.002, "Ts": 1e-3})
    check_duration({"duration": 2.0 + 1e-12, "Ts": 1e-3})     # within rounding
    with pytest.raises(ParameterError, match=r"'duration' = 0\.0015 is invalid: allowed a multiple of Ts = 0\.001 s$"):
        check_duration({"duration": 0.0015, "Ts": 1e-3})
    with pytest.raises(ParameterError):
        check_duration({"duration": 0.1 + 1e-7, "Ts": 1e-3})


def test_the_planning_settings_are_the_arm_the_inertia_and_the_grid():
    got = planning_settings({"mass_matrix": "published", "Ts": 0.002, "omega_n": 5.0, "case": "1a"})
    assert got == {"lengths": [1.0, 1.0, 1.0], "masses": [5.0, 2.0, 1.0], "thickness": 0.1, "g": 9.81,
                   "mass_matrix": "published", "Ts": 0.002, "duration": 2.0}
    with pytest.raises(ParameterError, match="'mass_matrix'"):
        planning_settings({"mass_matrix": "matlab"})


def test_a_planned_path_that_meets_a_singularity_is_refused(settings):
    """Case 5a from the stretched arm (the upper end of the reachable α_1A): J is singular on the way."""
    hi = math.degrees(orientation_range(1.5, 1.5)[1])
    with pytest.raises(ParameterError, match=r"allowed an orientation whose path stays in the workspace$"):
        plan_case(settings(case="5a", alpha_1a_deg=hi, duration=0.2))


def test_a_signal_stops_the_optimisation_between_generations_and_keeps_nothing(settings, cache):
    def signal_once(update):
        if update.stage == "de" and update.iteration == 1:
            os.kill(os.getpid(), signal.SIGINT)
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with pytest.raises(Interrupted) as stopped:
        plan_case(settings(case="1g", duration=0.1, opt_generations=50, opt_population=8), progress=signal_once)
    assert stopped.value.exit_code == EXIT_INTERRUPTED
    assert str(stopped.value) == (f"rrr {stopped.value.__cause__}: not cached, no process started (the optima "
                                  f"already in {cache} are kept); the same command starts this optimisation again")
    assert "after DE generation 1 of at most 50" in str(stopped.value)
    assert not cache.exists()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before   # the handlers are back


def test_the_case_of_the_settings_is_planned_with_its_settings(settings, cache):
    seen = []
    result = plan_case(settings(case="2g", mass_matrix="published", Ts=2e-3, duration=0.1, opt_generations=1,
                                opt_population=4, opt_polish_iterations=0, masses=[5.0, 2.0, 1.5]),
                       progress=seen.append)
    arm = RrrParams(masses=(5.0, 2.0, 1.5), mass_matrix="published")
    assert result.name == "2g" and result.from_cache is False and len(result.trajectory.t) == 51
    direct = run_case("2g", arm, settings=optimiser_settings({"opt_generations": 1, "opt_population": 4,
                                                              "opt_polish_iterations": 0, "opt_seed": 0}),
                      dt=2e-3, duration=0.1)
    assert result.alpha_1a == direct.alpha_1a and [u.stage for u in seen] == ["start", "de", "done"]
    assert len(list(cache.iterdir())) >= 1                   # an optimising case is cached in ARM_CACHE_DIR


@pytest.mark.parametrize("overrides, name, allowed", [
    ({"alpha_1a_deg": -30.0}, "alpha_1a_deg", "[-24.295, 114.295] deg"),
    ({"alpha_1a_deg": 120.0}, "alpha_1a_deg", "[-24.295, 114.295] deg"),
    ({"case": "1h", "alpha_1a_deg": 5.0}, "alpha_1a_deg", "optimises the orientation"),
    ({"case": "1b", "k": 0.5}, "k", "optimises k"),
    ({"case": "5a", "k": 0.5}, "k", "no gravity weight"),
    ({"k": 1.5}, "k", "[0.0, 1.0]"),
    ({"case": "6a"}, "case", "'1a'"),
    ({"duration": 0.0015}, "duration", "multiple of Ts"),
    ({"mass_matrix": "matlab"}, "mass_matrix", "'published'"),
    ({"opt_population": 1}, "opt_population", "[4, 100000]"),
])
def test_bad_settings_name_the_parameter_and_its_range(overrides, name, allowed, settings):
    with pytest.raises(ParameterError) as err:
        system.resolve("rrr", settings(**overrides))
    assert err.value.name == name and allowed in str(err.value)


def test_non_optimising_case_writes_no_cache(cache, settings):
    rrr_nodes(settings(case="1c"))
    assert not cache.exists()


def test_optimising_case_runs_first_prints_and_is_cached(cache, capsys, settings):
    tiny = settings(case="2g", mass_matrix="published", duration=0.5, opt_generations=2, opt_population=8,
                    opt_polish_iterations=0)
    first = by_name(rrr_nodes(tiny))["rrr_reference"]
    err = capsys.readouterr().err
    assert "DE generation 1" in err and "optimum alpha_1A" in err and "(optimised)" in err
    assert (cache / "rrr_optimum_cache.json").exists()
    second = by_name(rrr_nodes(tiny))["rrr_reference"]
    assert "from the cache" in capsys.readouterr().err
    assert second == first and first["k"] == 0.0
    direct = run_case("2g", PUBLISHED, duration=0.5, settings=optimiser_settings(
        {"opt_generations": 2, "opt_population": 8, "opt_polish_iterations": 0, "opt_seed": 0}))
    assert first["alpha_1a"] == direct.alpha_1a  # the optimum itself reaches the node
