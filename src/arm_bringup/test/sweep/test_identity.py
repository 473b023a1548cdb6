"""What identifies a sweep's run: its settings as `arm run` reads them back, its hash over the resolved settings and
the code, the code version, and which finished report counts as done (arm_bringup.sweep.identity)."""
import json
import math
from pathlib import Path

import pytest

from arm_analysis.study import SweepRun
from arm_bringup.sweep import identity
from arm_common import scenarios


@pytest.mark.parametrize("value", [1e-05, 0.1, 2.5e-4, 1e20, -3.0, math.inf, True, False, 7, "pd_ff", "3", "1.0",
                                   "true", "it's"])
def test_every_setting_reaches_arm_run_as_itself(value):
    text = identity.set_text("k", value)
    assert scenarios.parse_value(text) == value and type(scenarios.parse_value(text)) is type(value)


def test_a_setting_that_would_not_survive_the_command_line_is_refused():
    with pytest.raises(ValueError, match="does not survive"):
        identity.set_text("weights", (1.0, 2.0))   # a tuple reads back as the string "(1.0, 2.0)"


def test_the_hash_follows_the_resolved_settings_and_the_code():
    run = SweepRun("a", "flex2-point", {"controller": "pd", "duration": 0.3})
    same = SweepRun("other name", "flex2-point", {"duration": 0.3, "controller": "pd"})
    default = SweepRun("a", "flex2-point", {"controller": "pd", "duration": 0.3, "Ts": 0.001})   # the file's Ts
    assert identity.run_hash(run, "v1") == identity.run_hash(same, "v1") == identity.run_hash(default, "v1")
    assert identity.run_hash(run, "v1") != identity.run_hash(run, "v2")
    assert identity.run_hash(run, "v1") != identity.run_hash(SweepRun("a", "flex2-point", {"controller": "pd_ff",
                                                                                     "duration": 0.3}), "v1")


def test_the_code_version_is_a_hash_of_the_installed_sources():
    version = identity.code_version()
    assert version.startswith("src-") and version == identity.code_version()


def _write(results, name, mark):
    (results / name).mkdir(parents=True)
    (results / name / "report.json").write_text(json.dumps({"errors": {}, "sweep_run": mark}))


def test_only_a_final_outcome_of_the_same_hash_counts_as_done(tmp_path):
    _write(tmp_path, "ok", {"run_hash": "h", "status": "complete", "exit_code": 0})
    _write(tmp_path, "diverged", {"run_hash": "h", "status": "failed", "exit_code": 3})
    _write(tmp_path, "silent", {"run_hash": "h", "status": "failed", "exit_code": 4})
    _write(tmp_path, "stopped", {"run_hash": "h", "status": "interrupted", "exit_code": 130})
    _write(tmp_path, "old", {"run_hash": "other", "status": "complete", "exit_code": 0})
    done = {n for n in ("ok", "diverged", "silent", "stopped", "old", "missing")
            if identity.complete_report(tmp_path, n, "h") is not None}
    assert done == {"ok", "diverged"}


def test_a_float_in_exponent_form_keeps_a_mantissa_point_for_yaml():
    assert identity.set_text("Ts", 1e-05) == "1.0e-05"          # YAML 1.1 reads 1e-05 as a string
    assert identity.set_text("x", 2.5e-4) == "0.00025" and identity.set_text("x", 1.5e20) == "1.5e+20"
    assert identity.set_text("x", math.inf) == ".inf" and identity.set_text("x", -math.inf) == "-.inf"
    assert identity.set_text("on", True) == "true" and identity.set_text("on", False) == "false"
    assert identity.set_text("name", "3") == "'3'" and identity.set_text("name", "it's 1") == "it's 1"
    assert identity.set_text("name", "true") == "'true'" and identity.set_text("n", 7) == "7"
    assert identity.set_text("name", "'1'") == "'" + "''1''" + "'"     # quoted, its own quotes doubled


def test_the_error_names_the_setting_and_what_it_reads_back_as():
    with pytest.raises(ValueError) as refused:
        identity.set_text("weights", (1.0, 2.0))
    assert str(refused.value) == ("setting weights=(1.0, 2.0) does not survive `--set` (reads back as "
                                  "'(1.0, 2.0)')")


def test_the_resolved_settings_are_the_scenarios_with_the_overrides():
    scenario, settings = identity.resolved_settings(SweepRun("a", "flex2-point", {"controller": "pd"}))
    base = scenarios.load("flex2-point")
    assert scenario == "flex2-point" and settings == {**base.settings, "controller": "pd"}


def test_a_hash_is_twenty_hex_digits_of_the_sorted_identity():
    import hashlib
    run = SweepRun("a", "flex2-point", {"controller": "pd"})
    scenario, settings = identity.resolved_settings(run)
    text = json.dumps({"scenario": scenario, "settings": settings, "code": "v1"}, sort_keys=True, default=repr)
    assert identity.run_hash(run, "v1") == hashlib.sha256(text.encode()).hexdigest()[:20]


def test_a_packages_files_are_its_sources_and_scenarios_and_an_absent_package_has_none():
    listed = list(identity.package_files("arm_flex1"))
    files = dict(listed)
    assert len(files) == len(listed)                     # each once, though its scenarios may be installed twice
    assert "arm_flex1/model.py" in files and "arm_flex1/__init__.py" in files
    assert "arm_flex1/scenarios/flex1-step.yaml" in files
    assert all(path.is_file() for path in files.values())
    assert [name for name in files if name.endswith(".py")] == sorted(n for n in files if n.endswith(".py"))
    assert list(identity.package_files("arm_no_such_package")) == []
    assert list(identity.package_files("math")) == []   # a module, not a package
    json_dir = Path(json.__file__).parent.resolve()
    assert list(identity.package_files("json")) == [(f"json/{p.relative_to(json_dir)}", p)
                                                      for p in sorted(json_dir.rglob("*.py"))]


def test_the_code_version_is_the_hash_of_every_file_then_of_the_numerics_versions(monkeypatch, tmp_path):
    import hashlib
    import importlib.metadata
    first, second = tmp_path / "a.py", tmp_path / "b.py"
    first.write_bytes(b"x = 1\n")
    second.write_bytes(b"y = 2\n")
    files = {"arm_common": [("arm_common/a.py", first), ("arm_common/b.py", second)]}
    monkeypatch.setattr(identity, "package_files", lambda package: iter(files.get(package, [])))
    versions = {"numpy": "1.0", "scipy": "2.0"}

    def version(lib):
        if lib not in versions:
            raise importlib.metadata.PackageNotFoundError(lib)
        return versions[lib]
    monkeypatch.setattr(importlib.metadata, "version", version)
    h = hashlib.sha256()
    for name, path in files["arm_common"]:
        h.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(b"numpy==1.0\0scipy==2.0\0control absent\0")
    assert identity.code_version() == "src-" + h.hexdigest()[:16]
    second.write_bytes(b"y = 3\n")
    assert identity.code_version() != "src-" + h.hexdigest()[:16]


def test_the_project_and_every_registered_systems_package_are_hashed(monkeypatch):
    hashed = []
    monkeypatch.setattr(identity, "package_files", lambda package: hashed.append(package) or iter(()))
    identity.code_version()
    assert {"arm_common", "arm_sim", "arm_control", "arm_motor_drive", "arm_recording", "arm_analysis",
            "arm_bringup"} <= set(hashed)
    assert {"arm_flex1", "arm_flex2", "arm_rrr", "arm_rpp"} <= set(hashed) and hashed == sorted(set(hashed))
    assert identity.NUMERIC_LIBRARIES == ("numpy", "scipy", "control")


def test_the_commit_is_what_git_says_of_the_checkout_or_none(monkeypatch):
    import subprocess
    asked = []

    def git(argv, **options):
        asked.append((argv, options))
        return subprocess.CompletedProcess(argv, 0, stdout="0123abc\n", stderr="")
    monkeypatch.setattr(subprocess, "run", git)
    assert identity.git_commit() == "0123abc"
    assert asked == [(["git", "rev-parse", "HEAD"], {"capture_output": True, "text": True, "timeout": 10,
                                                     "cwd": Path(identity.__file__).resolve().parent})]
    monkeypatch.setattr(subprocess, "run", lambda argv, **o: subprocess.CompletedProcess(argv, 128, stdout=""))
    assert identity.git_commit() is None           # not a checkout

    def no_git(*args, **kwargs):
        raise OSError("no git")
    monkeypatch.setattr(subprocess, "run", no_git)
    assert identity.git_commit() is None

    def hangs(*args, **kwargs):
        raise subprocess.TimeoutExpired("git", 10)
    monkeypatch.setattr(subprocess, "run", hangs)
    assert identity.git_commit() is None


def test_a_report_that_is_not_json_or_has_no_mark_is_not_done(tmp_path):
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "report.json").write_text("{not json")
    (tmp_path / "bare").mkdir()
    (tmp_path / "bare" / "report.json").write_text("{}")
    assert identity.complete_report(tmp_path, "bad", "h") is None
    assert identity.complete_report(tmp_path, "bare", "h") is None
    _write(tmp_path, "ok", {"run_hash": "h", "status": "complete", "exit_code": 0})
    assert identity.complete_report(tmp_path, "ok", "h") == {"errors": {}, "sweep_run": {
        "run_hash": "h", "status": "complete", "exit_code": 0}}
    assert identity.FINAL_EXIT_CODES == (0, 3)


def test_a_link_a_rebuild_left_dangling_is_no_source(monkeypatch, tmp_path):
    """colcon never removes what it installed: a file moved to another package leaves a link to nothing."""
    from importlib.machinery import ModuleSpec
    package = tmp_path / "pkg"
    (package / "scenarios").mkdir(parents=True)
    (package / "a.py").write_text("x = 1\n")
    (package / "gone.py").symlink_to(tmp_path / "nowhere.py")
    (package / "scenarios" / "s.yaml").write_text("name: s\n")
    (package / "scenarios" / "moved.yaml").symlink_to(tmp_path / "nowhere.yaml")
    spec = ModuleSpec("pkg", None, is_package=True)
    spec.submodule_search_locations = [str(package)]
    monkeypatch.setattr("importlib.util.find_spec", lambda name: spec)
    monkeypatch.setattr(identity.scenarios, "package_scenario_dirs", lambda name: [package / "scenarios"])
    assert [name for name, _ in identity.package_files("pkg")] == ["pkg/a.py", "pkg/scenarios/s.yaml"]
