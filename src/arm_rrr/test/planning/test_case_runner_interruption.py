"""arm_rrr.planning.case_runner, stopped: the optimisation (DE then SLSQP) stops between two generations or
iterations when asked, and caches nothing of the stopped search."""
import pytest

from arm_rrr.model import RrrParams
from arm_rrr.planning.case_runner import run_case
from arm_rrr.planning.optimiser import OptimisationInterrupted, OptimiserSettings
from arm_rrr.planning.optimum_cache import CACHE_FILE

PUBLISHED = RrrParams(mass_matrix="published")


def test_should_stop_ends_the_search_after_the_generation_it_answers_and_caches_nothing(tmp_path):
    seen = []

    def stop_after_two():
        return sum(u.stage == "de" for u in seen) >= 2
    with pytest.raises(OptimisationInterrupted) as stopped:
        run_case("1g", PUBLISHED, settings=OptimiserSettings(maxiter=50, popsize=4, tol=0.0), cache_dir=tmp_path,
                 progress=seen.append, duration=0.5, should_stop=stop_after_two)
    assert stopped.value.stage == "de" and stopped.value.iteration == 2 and stopped.value.generations == 50
    assert "after DE generation 2 of at most 50" in str(stopped.value)
    assert [u.stage for u in seen] == ["start", "de", "de"]
    assert not (tmp_path / CACHE_FILE).exists()


def test_the_polish_stops_between_its_iterations_too(tmp_path):
    seen = []
    with pytest.raises(OptimisationInterrupted) as stopped:
        run_case("1g", PUBLISHED, settings=OptimiserSettings(maxiter=1, popsize=4, polish_maxiter=50),
                 cache_dir=tmp_path, progress=seen.append, duration=0.5,
                 should_stop=lambda: any(u.stage == "slsqp" for u in seen))
    assert stopped.value.stage == "slsqp" and "in SLSQP" in str(stopped.value)
    assert not (tmp_path / CACHE_FILE).exists()
