"""A node started by hand ends GRACE_S after the sim's final status (arm_common.run_end), and only then."""
import pytest

from arm_common.run_end import GRACE_S, EndAfterRun, is_end_of_run


@pytest.mark.parametrize("name,keys,final", [
    ("sim", ["exit_code", "steps"], True),
    ("sim", ["exit_code"], True),
    ("sim", ["steps", "step rate"], False),            # a progress status of the sim
    ("current_driver", ["exit_code"], False),          # another node's status
    ("simulator", ["exit_code"], False),
    ("", [], False),
])
def test_only_the_sims_status_with_its_exit_code_is_the_end_of_the_run(name, keys, final):
    assert is_end_of_run(name, keys) is final


def test_the_grace_counts_from_the_first_final_status():
    end = EndAfterRun(grace_s=2.0)
    assert not end.due(100.0)
    end.on_status("sim", ["steps"], 10.0)
    assert not end.due(100.0) and end.run_ended_at is None
    end.on_status("sim", ["exit_code"], 10.0)
    end.on_status("sim", ["exit_code"], 11.5)          # a late copy does not move the end
    assert end.run_ended_at == 10.0
    assert not end.due(11.999)
    assert end.due(12.0) and end.due(50.0)


def test_the_default_grace_is_the_stated_five_seconds():
    end = EndAfterRun()
    assert end.grace_s == GRACE_S == 5.0
    end.on_status("sim", iter(["exit_code"]), 0.0)     # keys may come as any iterable
    assert not end.due(4.99) and end.due(5.0)
