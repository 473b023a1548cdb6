"""A run's claim on its --out: a second run is refused (exit 2) while the first holds it, before the bag exists
(arm_bringup.out_claim)."""
import os

import pytest

from arm_bringup.launch_error import LaunchError
from arm_bringup.out_claim import OutClaim


def test_a_second_claim_on_the_same_out_is_refused_until_the_first_is_released(tmp_path):
    bag = tmp_path / "run"
    first = OutClaim(bag)
    assert first.path == tmp_path / ".run.lock" and first.path.is_file()
    with pytest.raises(LaunchError) as refused:
        OutClaim(bag)
    assert str(refused.value) == f"{bag} is being written by another arm run: choose another --out"
    assert refused.value.exit_code == 2 and not bag.exists()
    first.release()
    assert not first.path.exists()          # no lock file is left beside the bags
    OutClaim(bag).release()


def test_an_out_that_exists_is_refused_and_its_claim_let_go(tmp_path):
    (tmp_path / "run").mkdir()
    with pytest.raises(LaunchError) as refused:
        OutClaim(tmp_path / "run")
    assert str(refused.value) == f"{tmp_path / 'run'} exists already: choose another --out"
    assert refused.value.exit_code == 2
    (tmp_path / "run").rmdir()
    OutClaim(tmp_path / "run").release()    # the refused claim did not keep the lock


def test_the_folder_of_the_bag_is_made(tmp_path):
    claim = OutClaim(tmp_path / "new" / "deeper" / "run")
    assert (tmp_path / "new" / "deeper").is_dir()
    claim.release()


def test_a_release_leaves_a_lock_file_another_run_has_put_in_its_place(tmp_path):
    bag = tmp_path / "run"
    first = OutClaim(bag)
    os.unlink(first.path)                   # the file went (another run released it) ...
    second = OutClaim(bag)                  # ... and another run's claim made a new one
    first.release()
    assert second.path.is_file()
    with pytest.raises(LaunchError, match="being written by another arm run"):
        OutClaim(bag)
    second.release()
    assert not second.path.exists()


def test_a_release_after_the_lock_file_went_is_quiet(tmp_path):
    claim = OutClaim(tmp_path / "run")
    os.unlink(claim.path)
    claim.release()
    assert not claim.path.exists()
