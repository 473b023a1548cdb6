"""What identifies a sweep's run: the hash of its scenario, its settings after overrides and the code version
(the project's installed sources and the numerics libraries' versions), and the finished report that carries it.

A run whose report.json carries the same hash and a final outcome (exit 0, or 3: diverged, a deterministic
result in lockstep) is skipped when the sweep is started again with the same results folder.
"""
from __future__ import annotations

import hashlib
import json
import math
import subprocess
from pathlib import Path

from arm_analysis.study import SweepRun
from arm_common import scenarios, system

# Exit codes of `arm run` that end a run for good: done, and diverged (lockstep makes it deterministic).
FINAL_EXIT_CODES = (0, 3)
PROJECT_PACKAGES = ("arm_common", "arm_sim", "arm_control", "arm_motor_drive", "arm_recording",
                    "arm_analysis", "arm_bringup")
NUMERIC_LIBRARIES = ("numpy", "scipy", "control")


def package_files(package: str):
    from importlib.util import find_spec
    spec = find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        return
    root = Path(list(spec.submodule_search_locations)[0]).resolve()
    for f in sorted(root.rglob("*.py")):
        if f.is_file():   # not a link a rebuild left dangling (colcon never removes what it installed)
            yield f"{package}/{f.relative_to(root)}", f
    seen = set()
    for d in scenarios.package_scenario_dirs(package):
        for f in sorted(d.glob("*.yaml")):
            if f.name not in seen and f.is_file():
                seen.add(f.name)
                yield f"{package}/scenarios/{f.name}", f


def code_version() -> str:
    """The hash of every installed source file of the project (each registered system's package too) and of
    the numerics libraries' versions: equal on every machine that runs the same code."""
    from importlib.metadata import PackageNotFoundError, entry_points, version
    packages = set(PROJECT_PACKAGES) | {ep.value.split(":")[0].split(".")[0]
                                        for ep in entry_points(group=system.ENTRY_POINT_GROUP)}
    h = hashlib.sha256()
    for package in sorted(packages):
        for name, path in package_files(package):
            h.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    for lib in NUMERIC_LIBRARIES:
        try:
            h.update(f"{lib}=={version(lib)}\0".encode())
        except PackageNotFoundError:
            h.update(f"{lib} absent\0".encode())
    return "src-" + h.hexdigest()[:16]


def git_commit() -> str | None:
    """The checkout's commit, for the record (the code version is the source hash: a tree may be edited)."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10,
                             cwd=Path(__file__).resolve().parent)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None


def set_text(key: str, value) -> str:
    """`--set` text that `arm run` parses back to exactly `value` (a string that YAML reads as something else
    is quoted; anything else that does not come back is refused: the hash would lie)."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = ".inf" if value == math.inf else "-.inf" if value == -math.inf else repr(value)
        if "e" in text and "." not in text.split("e")[0]:   # YAML 1.1 reads 1e-05 as a string
            mantissa, exponent = text.split("e")
            text = f"{mantissa}.0e{exponent}"
    else:
        text = str(value)
        if isinstance(value, str) and scenarios.parse_value(text) != value:   # "3" would arrive as 3
            text = "'" + value.replace("'", "''") + "'"
    parsed = scenarios.parse_value(text)
    if parsed != value or type(parsed) is not type(value):
        raise ValueError(f"setting {key}={value!r} does not survive `--set` (reads back as {parsed!r})")
    return text


def resolved_settings(run: SweepRun) -> tuple[str, dict]:
    """(scenario name, its settings after the run's overrides), as `arm run` will see them."""
    scn = scenarios.load(run.scenario).with_overrides(
        {k: scenarios.parse_value(set_text(k, v)) for k, v in run.overrides.items()})
    return scn.name, scn.settings


def run_hash(run: SweepRun, version: str) -> str:
    scenario, settings = resolved_settings(run)
    text = json.dumps({"scenario": scenario, "settings": settings, "code": version}, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def complete_report(results: Path, name: str, hash_: str) -> dict | None:
    """The report of a finished run of this identity in `results`, or None."""
    try:
        report = json.loads((results / name / "report.json").read_text())
    except (OSError, ValueError):
        return None
    mark = report.get("sweep_run", {})
    if mark.get("run_hash") == hash_ and mark.get("status") in ("complete", "failed") \
            and mark.get("exit_code") in FINAL_EXIT_CODES:
        return report
    return None
