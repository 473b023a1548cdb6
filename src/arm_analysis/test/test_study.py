"""A study's runs (arm_analysis.study.SweepRun): a value, named, with its scenario and its own overrides."""
import dataclasses

import pytest

from arm_analysis.study import SweepRun


def test_a_run_is_a_value_of_its_name_scenario_and_overrides():
    run = SweepRun("pd-fast", "flex2-point", {"controller": "pd"})
    assert (run.name, run.scenario, run.overrides) == ("pd-fast", "flex2-point", {"controller": "pd"})
    assert run == SweepRun("pd-fast", "flex2-point", {"controller": "pd"}) != SweepRun("pd", "flex2-point")
    with pytest.raises(dataclasses.FrozenInstanceError):
        run.name = "other"


def test_without_overrides_each_run_has_an_empty_mapping_of_its_own():
    a, b = SweepRun("a", "flex2-point"), SweepRun("b", "flex2-point")
    assert a.overrides == {} and a.overrides is not b.overrides
    assert [f.name for f in dataclasses.fields(SweepRun)] == ["name", "scenario", "overrides"]
