"""Parameter files for starting a scenario's nodes without `arm run` (arm_bringup.params_export): one file per
node in the launcher's format, the scenario's overrides applied and checked, and its command line."""
from __future__ import annotations

import pytest
import yaml

from arm_bringup import params_export
from arm_bringup.process_plan import write_params_file
from arm_common import run_description, scenarios, system

SCENARIO = "flex2-point"


def expected_nodes(overrides: dict | None = None, bag: str = f"bags/{SCENARIO}") -> list[system.NodeSpec]:
    """What `arm run flex2-point` starts (the system resolves the settings, the sim describes the run), after the
    recorder."""
    scn = scenarios.load(SCENARIO).with_overrides(overrides or {})
    recorder = system.NodeSpec("arm_recording", "recorder", "recorder", {"bag": bag})
    return [recorder] + run_description.describe_run(system.resolve(scn.system, scn.settings), scn)


def test_the_nodes_are_the_recorder_then_the_flex2_point_stack_the_sim_last():
    names = [n.name for n in params_export.node_specs(SCENARIO)]
    assert names == ["recorder", "reference", "lqr_pid", "feedforward", "current_driver", "sim"]
    assert [(n.name, n.params) for n in params_export.node_specs(SCENARIO)] == [
        (n.name, n.params) for n in expected_nodes()]


def test_the_recorder_writes_to_bags_scenario_unless_told_otherwise():
    assert params_export.default_bag(SCENARIO) == f"bags/{SCENARIO}"
    recorder = params_export.node_specs(SCENARIO, bag="bags/mine")[0]
    assert (recorder.package, recorder.executable, recorder.name, recorder.params) == (
        "arm_recording", "recorder", "recorder", {"bag": "bags/mine"})


def test_export_writes_one_launcher_format_file_per_node(tmp_path):
    paths = params_export.export(SCENARIO, tmp_path)
    nodes = expected_nodes()
    assert [p.name for p in paths] == [f"{n.name}.yaml" for n in nodes]
    for path, node in zip(paths, nodes):
        reference = tmp_path / "reference_format" / path.name
        reference.parent.mkdir(exist_ok=True)
        write_params_file(reference, node.name, node.params)
        assert path.read_text() == reference.read_text()
        data = yaml.safe_load(path.read_text())
        assert data == {node.name: {"ros__parameters": node.params}}
    recorder = yaml.safe_load((tmp_path / "recorder.yaml").read_text())["recorder"]["ros__parameters"]
    assert recorder == {"bag": f"bags/{SCENARIO}"}


def test_export_applies_overrides_and_rejects_bad_settings(tmp_path):
    paths = params_export.export(SCENARIO, tmp_path / "pd", {"controller": "pd", "Ts": 0.0005})
    assert "feedforward.yaml" not in {p.name for p in paths}
    sim = yaml.safe_load((tmp_path / "pd" / "sim.yaml").read_text())["sim"]["ros__parameters"]
    assert sim["Ts"] == 0.0005 and "feedforward" not in sim["wait_for_nodes"].split(",")
    with pytest.raises(ValueError, match="'Ts'"):
        params_export.export(SCENARIO, tmp_path / "bad", {"Ts": -1.0})
    with pytest.raises(ValueError, match="no_such_setting"):
        params_export.export(SCENARIO, tmp_path / "bad", {"no_such_setting": 1})


def test_main_is_the_command_line(tmp_path, capsys):
    assert params_export.main([SCENARIO, str(tmp_path / "out"), "--set", "controller=pid_ff"]) == 0
    lqr = yaml.safe_load((tmp_path / "out" / "lqr_pid.yaml").read_text())["lqr_pid"]["ros__parameters"]
    assert lqr["integral"] is True
    assert str(tmp_path / "out" / "sim.yaml") in capsys.readouterr().out
    assert params_export.main([SCENARIO, str(tmp_path / "bad"), "--set", "Ts=-1"]) == 2


def test_the_command_line_prints_every_file_in_launch_order_and_names_a_bad_setting(tmp_path, capsys):
    assert params_export.main([SCENARIO, str(tmp_path / "out")]) == 0
    assert capsys.readouterr().out.splitlines() == [str(tmp_path / "out" / f"{n.name}.yaml") for n in expected_nodes()]
    assert params_export.main([SCENARIO, str(tmp_path / "bad"), "--set", "no_such_setting=1"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("params_export: ") and "no_such_setting" in err and err.count("\n") == 1
    assert params_export.main(["no-such-scenario", str(tmp_path / "none")]) == 2
    assert capsys.readouterr().err.startswith("params_export: ")


def test_the_module_run_as_a_script_is_its_command_line(tmp_path):
    import subprocess
    import sys
    done = subprocess.run([sys.executable, "-m", "arm_bringup.params_export", SCENARIO, str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and (tmp_path / "o" / "sim.yaml").is_file()
    assert done.stdout.splitlines()[-1] == str(tmp_path / "o" / "sim.yaml")


def test_the_help_says_each_argument(capsys):
    with pytest.raises(SystemExit) as done:
        params_export.main(["--help"])
    assert done.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert text.startswith("usage: python -m arm_bringup.params_export [-h] [--set KEY=VALUE] scenario out_dir "
                           "write one ROS 2 parameter file per node of a scenario ")
    for said in ("scenario scenario name or file (e.g. flex2-point)", "out_dir directory for the <node>.yaml files",
                 "--set KEY=VALUE override a scenario setting"):
        assert said in text, said


def test_the_folder_is_made_with_its_parents(tmp_path):
    paths = params_export.export(SCENARIO, tmp_path / "a" / "b")
    assert paths[0] == tmp_path / "a" / "b" / "recorder.yaml" and paths[0].is_file()
