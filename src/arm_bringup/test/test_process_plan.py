"""What starts each process of a run: commands as `ros2 run` gives them, parameter files, container manifests and
the shared environment (arm_bringup.process_plan), against a stand-in install prefix."""
import json
import os

import numpy as np
import pytest
import yaml

from arm_bringup import process_plan
from arm_bringup.launch_error import LaunchError
from arm_bringup.run_folder import RunFolder
from arm_common.system import NodeSpec


@pytest.fixture
def prefixes(tmp_path, monkeypatch):
    """Two install prefixes on AMENT_PREFIX_PATH (an empty entry between them), each with executables."""
    first, second = tmp_path / "overlay", tmp_path / "underlay"
    for prefix, package, executable in ((first, "arm_control", "lqr_pid"), (second, "arm_control", "lqr_pid"),
                                        (second, "arm_sim", "sim"), (second, "arm_bringup", "composed")):
        (prefix / "lib" / package).mkdir(parents=True, exist_ok=True)
        (prefix / "lib" / package / executable).write_text("#!/bin/sh\n")
    (second / "lib" / "arm_sim" / "folder_not_file").mkdir()
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join([str(first), "", str(second)]))
    return first, second


def test_an_executable_is_found_in_the_first_prefix_that_has_it(prefixes):
    first, second = prefixes
    assert process_plan.find_executable("arm_control", "lqr_pid") == first / "lib" / "arm_control" / "lqr_pid"
    assert process_plan.find_executable("arm_sim", "sim") == second / "lib" / "arm_sim" / "sim"


@pytest.mark.parametrize("package, executable", [("arm_sim", "nosuch"), ("arm_sim", "folder_not_file"),
                                                 ("nosuch", "sim")])
def test_a_missing_executable_says_how_to_build_it(prefixes, package, executable):
    with pytest.raises(LaunchError) as missing:
        process_plan.find_executable(package, executable)
    assert str(missing.value) == (f"executable {package}/{executable} not found on AMENT_PREFIX_PATH: source the "
                                  f"workspace that builds {package} (. WS/install/setup.sh), or ./arm build for "
                                  "this project's")
    assert missing.value.exit_code == 2


def test_an_empty_prefix_is_not_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "lib" / "arm_sim").mkdir(parents=True)
    (tmp_path / "lib" / "arm_sim" / "sim").write_text("")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("AMENT_PREFIX_PATH", "")
    with pytest.raises(LaunchError):
        process_plan.find_executable("arm_sim", "sim")
    monkeypatch.delenv("AMENT_PREFIX_PATH")
    with pytest.raises(LaunchError):
        process_plan.find_executable("arm_sim", "sim")


def test_a_parameter_file_is_ros2s_format_with_plain_values(tmp_path):
    path = tmp_path / "sim.yaml"
    process_plan.write_params_file(path, "sim", {"Ts": np.float64(0.001), "steps": 3, "name": "x", "on": True,
                                                 "gains": [1.0, 2.0]})
    assert path.read_text() == ("sim:\n  ros__parameters:\n    Ts: 0.001\n    gains:\n    - 1.0\n    - 2.0\n"
                                "    name: x\n    'on': true\n    steps: 3\n")
    assert type(yaml.safe_load(path.read_text())["sim"]["ros__parameters"]["Ts"]) is float


def test_the_environment_is_this_processs_with_the_runs_domain_and_loopback(monkeypatch):
    monkeypatch.setenv("ARM_TEST_MARK", "kept")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    env = process_plan.node_environment(17)
    assert env["ARM_TEST_MARK"] == "kept"
    assert {k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "OPENBLAS_NUM_THREADS",
                                "OMP_NUM_THREADS", "PYTHONUNBUFFERED")} == {
        "ROS_DOMAIN_ID": "17", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"   # a copy: this process keeps its own


def test_the_recorder_is_a_node_of_arm_recording_given_the_bag_and_the_run_info(tmp_path):
    spec = process_plan.recorder_spec(tmp_path / "bag", tmp_path / "run_info.json")
    assert (spec.package, spec.executable, spec.name) == ("arm_recording", "recorder", "recorder")
    assert spec.params == {"bag": str(tmp_path / "bag"), "run_info": str(tmp_path / "run_info.json")}


def test_a_runs_split_settings_go_to_its_recorder_checked_and_nothing_else(tmp_path):
    from arm_common.parameters import ParameterError
    settings = {"controller": "pd", "max_bag_size": 1_000_000, "max_bag_duration": 60}
    spec = process_plan.recorder_spec(tmp_path / "bag", tmp_path / "i.json", settings)
    assert spec.params == {"bag": str(tmp_path / "bag"), "run_info": str(tmp_path / "i.json"),
                           "max_bag_size": 1_000_000, "max_bag_duration": 60.0}
    with pytest.raises(ParameterError, match="^parameter 'max_bag_duration' = -1 is invalid"):
        process_plan.recorder_spec(tmp_path / "bag", tmp_path / "i.json", {"max_bag_duration": -1})


SPECS = [NodeSpec("arm_control", "lqr_pid", "lqr_pid", {"Ts": 0.001}),
         NodeSpec("arm_sim", "sim", "sim", {"Ts": 0.001, "system": "flex2"})]


def test_every_node_gets_its_parameter_file_in_the_runs_folder(tmp_path):
    folder = RunFolder(tmp_path / "bag")
    folder.create()
    files = process_plan.write_params_files(SPECS, folder)
    assert files == {"lqr_pid": folder.params_file("lqr_pid"), "sim": folder.params_file("sim")}
    assert yaml.safe_load(files["sim"].read_text()) == {"sim": {"ros__parameters": {"Ts": 0.001,
                                                                                    "system": "flex2"}}}


def test_a_lone_node_runs_its_executable_renamed_with_its_parameter_file(prefixes, tmp_path):
    first, _ = prefixes
    assert process_plan.node_command(SPECS[0], tmp_path / "p.yaml") == [
        str(first / "lib" / "arm_control" / "lqr_pid"), "--ros-args", "-r", "__node:=lqr_pid", "--params-file",
        str(tmp_path / "p.yaml")]


def test_a_container_runs_composed_with_a_manifest_of_its_nodes(prefixes, tmp_path):
    _, second = prefixes
    params = {"lqr_pid": tmp_path / "lqr_pid.yaml", "sim": tmp_path / "sim.yaml"}
    manifest = tmp_path / "lqr_pid+sim.json"
    assert process_plan.container_command(SPECS, params, manifest) == [
        str(second / "lib" / "arm_bringup" / "composed"), "--manifest", str(manifest)]
    assert manifest.read_text() == json.dumps([
        {"package": "arm_control", "executable": "lqr_pid", "name": "lqr_pid", "params": str(params["lqr_pid"])},
        {"package": "arm_sim", "executable": "sim", "name": "sim", "params": str(params["sim"])}], indent=2)
    assert process_plan.manifest_entry(SPECS[1], params["sim"]) == json.loads(manifest.read_text())[1]


def test_a_container_with_a_missing_executable_is_refused_before_its_manifest(prefixes, tmp_path):
    broken = [SPECS[0], NodeSpec("arm_control", "nosuch", "nosuch", {})]
    with pytest.raises(LaunchError, match="^executable arm_control/nosuch not found"):
        process_plan.container_command(broken, {"lqr_pid": tmp_path / "a", "nosuch": tmp_path / "b"},
                                       tmp_path / "m.json")
    assert not (tmp_path / "m.json").exists()
