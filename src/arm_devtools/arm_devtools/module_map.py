"""The project's modules as the tests see them: every module under src/, what it imports, which of them need
no ROS, and the unit tests that mirror each (src/<package>/test/<subpackage>/test_<module>.py, and
test_<module>_<behaviour>.py beside it).

Read from the source text (ast), nothing imported: the mutation runner and the repository's layout tests use
it on a checkout without a build.
"""
from __future__ import annotations

import ast
from pathlib import Path

# Top-level names that mean ROS: the client library, launch, and the message packages (`*_msgs`, interfaces).
ROS_ROOTS = ("rclpy", "launch", "launch_ros", "rosidl_runtime_py", "rosgraph_msgs", "builtin_interfaces",
             "rcl_interfaces", "composition_interfaces")


def project_modules(root: Path) -> dict[str, Path]:
    """Every module of every package under `root`/src, by dotted name (packages by their __init__)."""
    found = {}
    for package_dir in sorted((root / "src").iterdir()):
        inner = package_dir / package_dir.name
        if not (package_dir / "package.xml").is_file() or not inner.is_dir():
            continue
        for path in sorted(inner.rglob("*.py")):
            parts = path.relative_to(package_dir).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _imports(name: str, path: Path):
    """(what `name` imports: each statement's module names), at the top or inside a function."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            yield [a.name for a in node.names], []
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                stem = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(stem + ([base] if base else []))
            yield [base], [f"{base}.{a.name}" for a in node.names]


def imported_names(name: str, path: Path) -> set[str]:
    """Every module name `name` imports, and every `module.name` it takes from one."""
    return {n for modules, members in _imports(name, path) for n in modules + members}


def import_graph(root: Path) -> dict[str, set[str]]:
    """module -> the project modules it imports. `from pkg import module` loads pkg's __init__ but takes nothing
    of it: an edge to pkg.module, none to pkg."""
    modules = project_modules(root)
    graph = {}
    for name, path in modules.items():
        edges = set()
        for bases, members in _imports(name, path):
            submodules = [m for m in members if m in modules]
            edges |= set(submodules)
            if not members or len(submodules) < len(members):
                edges |= {b for b in bases if b in modules}
        graph[name] = edges - {name}
    return graph


def needs_ros(root: Path) -> set[str]:
    """The project modules that import ROS, directly or through another project module."""
    modules = project_modules(root)
    direct = {name for name, path in modules.items()
              if any(n.split(".")[0] in ROS_ROOTS or n.split(".")[0].endswith("_msgs")
                     for n in imported_names(name, path))}
    graph = {name: {n for n in imported_names(name, path) if n in modules} for name, path in modules.items()}
    ros, changed = set(direct), True
    while changed:
        changed = False
        for name, targets in graph.items():
            if name not in ros and targets & ros:
                ros.add(name)
                changed = True
    return ros


def mirrored_tests(root: Path, name: str) -> list[Path]:
    """The unit tests of module `name`: test_<module>.py and test_<module>_*.py in its package's test/ folder,
    under the same subpackage folders. A test_<module>_<more>.py whose name starts with a longer module of the
    same folder is that module's (test_foxglove_bridge_parameters.py is not foxglove_bridge's)."""
    package, *rest = name.split(".")
    if not rest:
        return []
    folder = root / "src" / package / "test" / Path(*rest[:-1])
    source = root / "src" / package / package / Path(*rest[:-1])
    siblings = {p.stem for p in source.glob("*.py")} | {p.parent.name for p in source.glob("*/__init__.py")}
    found = sorted(folder.glob(f"test_{rest[-1]}.py")) + sorted(folder.glob(f"test_{rest[-1]}_*.py"))
    return [path for path in found if owner(path.stem[len("test_"):], siblings) == rest[-1]]


def owner(tested: str, modules: set[str]) -> str | None:
    """The module a test file named test_<tested>.py belongs to: the longest of `modules` that `tested` is, or
    starts with followed by '_'."""
    owners = [m for m in modules if tested == m or tested.startswith(m + "_")]
    return max(owners, key=len) if owners else None


def modules_without_tests(root: Path) -> list[str]:
    """Every module (packages' __init__ aside) that has no mirrored test file."""
    return [name for name, path in project_modules(root).items()
            if path.name != "__init__.py" and not mirrored_tests(root, name)]


def cycle(graph: dict[str, set[str]]) -> list[str]:
    """One cycle of an import graph (its modules in order, the first repeated at the end), or []."""
    state: dict[str, str] = {}

    def visit(node, path):
        state[node] = "open"
        for nxt in sorted(graph.get(node, ())):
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
