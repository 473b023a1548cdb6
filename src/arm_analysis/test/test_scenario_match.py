"""A run that names no scenario (nodes started by hand) is recognised as the scenario whose resolved nodes
have the parameters it recorded (arm_analysis.scenario_match)."""
import math

import pytest

from arm_analysis import scenario_match as sm
from arm_common import scenarios, system
from arm_common.parameters import validate


@pytest.fixture(scope="module")
def by_hand():
    """flex2's nodes as `ros2 run` starts them: every parameter its schema's default (no file, no -p)."""
    specs = system.resolve("flex2", scenarios.load("flex2-point").settings)
    return {spec.name: validate(spec.schema, {}) for spec in specs}


def test_nodes_with_their_defaults_are_flex2s_published_point_case(by_hand):
    assert by_hand["sim"]["wait_for_nodes"] == "auto" and by_hand["sim"]["scenario"] == ""
    assert sm.matching_scenario("flex2", by_hand).name == "flex2-point"
    info = sm.described({"system": "flex2", "nodes": by_hand})
    assert info["scenario"] == "flex2-point" and info["window"] == [15.0, 20.0]   # Table 3's window
    assert info["settings"]["controller"] == "pd_ff" and info["settings"]["current_limit"] == math.inf


def test_one_parameter_apart_is_no_scenario(by_hand):
    changed = {**by_hand, "current_driver": {**by_hand["current_driver"], "current_limit": 5.0}}
    assert sm.matching_scenario("flex2", changed) is None
    info = {"system": "flex2", "nodes": changed}
    assert sm.described(info) is info
    missing = {k: v for k, v in by_hand.items() if k != "feedforward"}   # pd_ff needs its feedforward
    assert sm.matching_scenario("flex2", missing) is None


def test_only_the_parameters_that_describe_the_start_are_not_compared():
    assert sm.DESCRIBING == {"scenario", "run_settings", "window", "wait_for_nodes", "progress_every_s"}
    assert sm.same_parameters({"Ts": 1e-3, "wait_for_nodes": "a,b", "window": [0, 1]},
                              {"Ts": 1e-3, "wait_for_nodes": "auto", "scenario": "x"})
    assert not sm.same_parameters({"Ts": 1e-3}, {"Ts": 2e-3})
    assert not sm.same_parameters({"Ts": 1e-3}, {"Ts": 1e-3, "duration": 1.0})


def test_a_run_that_names_its_scenario_or_no_system_is_left_as_it_is(by_hand):
    named = {"system": "flex2", "scenario": "flex2-rotating", "nodes": by_hand}
    assert sm.described(named) is named
    for info in ({"nodes": by_hand}, {"system": "flex2", "nodes": {}}, {}):
        assert sm.described(info) is info
    assert sm.matching_scenario("rrr", by_hand) is None   # another arm's scenarios do not fit


def test_a_scenario_of_the_whole_run_adds_no_window(monkeypatch):
    whole = scenarios.Scenario("s", "flex2", "", {}, (0.0, math.inf))
    monkeypatch.setattr(sm, "matching_scenario", lambda name, nodes: whole)
    info = sm.described({"system": "flex2", "nodes": {"sim": {}}})
    assert info == {"system": "flex2", "nodes": {"sim": {}}, "scenario": "s", "settings": {}}
