"""arm_analysis stands alone: importing it reaches no launch code and no ROS, `import arm_analysis` stays light,
and its modules import each other in one direction only (no cycle, not even through a function's import)."""
import ast
import importlib.util
import json
import pkgutil
import subprocess
import sys
from pathlib import Path

import arm_analysis

PACKAGE_DIR = Path(arm_analysis.__file__).parent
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


def _imports(path: Path, name: str) -> set:
    """Every arm_analysis module that `name` imports, at the top or inside a function."""
    found = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1] + ([base] if base else []))
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names}   # `from arm_analysis import drive`
    return {m for m in found if m.startswith("arm_") and m != name}


def import_graph() -> dict:
    names = set(modules()) | {"arm_analysis"}
    graph = {}
    for name in names:
        top, *rest = name.split(".")
        package_dir = Path(importlib.util.find_spec(top).submodule_search_locations[0])
        rel = Path(*rest)
        path = package_dir / rel / "__init__.py" if (package_dir / rel).is_dir() else package_dir / f"{rel}.py"
        graph[name] = {m for m in _imports(path, name) if m in names}
    return graph


def cycle(graph: dict) -> list:
    """One import cycle of the graph, or []."""
    state = {}

    def visit(node, path):
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt, path + [nxt])
                if found:
                    return found
        state[node] = "done"
        return []

    for start in sorted(graph):
        if start not in state:
            found = visit(start, [start])
            if found:
                return found
    return []


def test_no_import_cycle_in_arm_analysis():
    graph = import_graph()
    # The three that imported each other: the flex2 analysis uses the drive and loop-timing analyses, never back.
    assert {"arm_analysis.drive", "arm_analysis.loop_timing"} <= graph["arm_flex2.analysis"]
    assert "arm_flex2.analysis" not in graph["arm_analysis.drive"] | graph["arm_analysis.loop_timing"]
    assert cycle(graph) == []


def test_the_cycle_finder_finds_one():
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"b"}, "b": set()}) == []
