"""arm_analysis stands alone: importing it reaches no launch code and no ROS, `import arm_analysis` stays light,
and its modules import each other in one direction only (no cycle, not even through a function's import)."""
import json
import pkgutil
import subprocess
import sys
from pathlib import Path

import arm_analysis
from arm_devtools import module_map

PACKAGE_DIR = Path(arm_analysis.__file__).parent
REPO = Path(__file__).resolve().parents[3]
FORBIDDEN = ("arm_bringup.launcher", "arm_bringup.cli", "arm_bringup.sweep", "launch", "rclpy")


# The analysis of each built-in arm: its report and what the report reads.
ARM_ANALYSIS = ("arm_flex2.report", "arm_flex2.analysis", "arm_flex2.published_tables", "arm_rrr.report",
                "arm_rpp.report", "arm_flex1.report")


def modules() -> list[str]:
    return sorted(m.name for m in pkgutil.walk_packages([str(PACKAGE_DIR)], "arm_analysis.")) + list(ARM_ANALYSIS)


def imported_after(code: str) -> set:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys, json; print(json.dumps(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True)
    return set(json.loads(out.stdout.splitlines()[-1]))


def test_importing_every_module_reaches_no_launch_code_and_no_ros():
    names = modules()
    assert {"arm_analysis.recording", "arm_analysis.report_writer", "arm_flex2.report"} <= set(names)
    loaded = imported_after("import importlib\n" + "\n".join(f"importlib.import_module({n!r})" for n in names))
    assert set(names) <= loaded
    assert not [m for m in loaded if m in FORBIDDEN or m.startswith("rclpy.") or m.startswith("launch.")]


def test_import_arm_analysis_is_light():
    loaded = imported_after("from arm_analysis import load")
    assert "matplotlib" not in loaded and "arm_flex2.report" not in loaded


def import_graph() -> dict:
    """The project's import graph (arm_devtools.module_map) among arm_analysis and the arms' analyses."""
    names = set(modules()) | {"arm_analysis"}
    return {name: targets & names for name, targets in module_map.import_graph(REPO).items() if name in names}


def test_no_import_cycle_in_arm_analysis():
    graph = import_graph()
    assert set(graph) == set(modules()) | {"arm_analysis"}                  # every one of them read
    # The three that imported each other: the flex2 analysis uses the drive and loop-timing analyses, never back.
    assert {"arm_analysis.drive", "arm_analysis.loop_timing"} <= graph["arm_flex2.analysis"]
    assert "arm_flex2.analysis" not in graph["arm_analysis.drive"] | graph["arm_analysis.loop_timing"]
    assert module_map.cycle(graph) == []
