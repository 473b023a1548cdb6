"""No module of the project imports itself back through others: the import graph of every package under src/
(imports at the top and inside functions alike) has no cycle, and the packages keep their layering."""
from __future__ import annotations

from pathlib import Path

import pytest

from arm_devtools.module_map import cycle, import_graph

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def graph():
    return import_graph(REPO)


def test_the_cycle_finder_finds_one_and_only_one_that_is_there():
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"b"}, "b": set(), "c": {"a"}}) == []


def test_the_graph_sees_imports_at_the_top_and_inside_functions(graph):
    assert "arm_bringup.launcher" in graph["arm_bringup.scenario_run"]      # at the top
    assert "arm_flex2.control" in graph["arm_flex2.system"]                 # inside flex2_twin
    assert "arm_bringup" not in graph["arm_bringup.launcher"]               # `from arm_bringup import layout`
    assert len(graph) > 150


def test_no_module_imports_itself_back(graph):
    assert cycle(graph) == []


def test_the_framework_packages_import_no_arm_package(graph):
    arms = ("arm_flex1", "arm_flex2", "arm_rrr", "arm_rpp")
    framework = ("arm_common", "arm_sim", "arm_control", "arm_motor_drive", "arm_recording", "arm_analysis")
    offending = {name: sorted(t for t in targets if t.startswith(arms))
                 for name, targets in graph.items() if name.startswith(framework)}
    assert {k: v for k, v in offending.items() if v} == {}
