"""A run's claim on its --out: a second run is refused (exit 2) while the first holds it, before the bag exists."""
import pytest

from arm_bringup.launcher import LaunchError, OutClaim


def test_a_second_claim_on_the_same_out_is_refused_until_the_first_is_released(tmp_path):
    bag = tmp_path / "run"
    first = OutClaim(bag)
    with pytest.raises(LaunchError, match="being written by another arm run") as refused:
        OutClaim(bag)
    assert refused.value.exit_code == 2 and not bag.exists()
    first.release()
    assert not first.path.exists()          # no lock file is left beside the bags
    OutClaim(bag).release()


def test_an_out_that_exists_is_refused(tmp_path):
    (tmp_path / "run").mkdir()
    with pytest.raises(LaunchError, match="exists already") as refused:
        OutClaim(tmp_path / "run")
    assert refused.value.exit_code == 2
