"""What starts each process of a run: its command line as `ros2 run` would give it, the ROS 2 parameter file of
every node, a container's manifest (arm_bringup.composed), and the environment every process shares."""
from __future__ import annotations

import os
from pathlib import Path

import yaml

from arm_bringup.launch_error import LaunchError
from arm_bringup.run_folder import RunFolder
from arm_common import strict_json
from arm_common.system import NodeSpec


def find_executable(package: str, executable: str) -> Path:
    """<prefix>/lib/<package>/<executable> on AMENT_PREFIX_PATH, as `ros2 run` looks it up; LaunchError (exit 2)
    when no sourced workspace has it."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        candidate = Path(prefix) / "lib" / package / executable
        if prefix and candidate.is_file():
            return candidate
    raise LaunchError(f"executable {package}/{executable} not found on AMENT_PREFIX_PATH: source the workspace "
                      f"that builds {package} (. WS/install/setup.sh), or ./arm build for this project's", 2)


def write_params_file(path: Path, node: str, params: dict) -> None:
    """A ROS 2 parameter file (`node: ros__parameters: {...}`), keys sorted, numpy floats as plain floats."""
    def plain(v):
        return float(v) if isinstance(v, float) else v
    path.write_text(yaml.safe_dump({node: {"ros__parameters": {k: plain(v) for k, v in params.items()}}},
                                   sort_keys=True))


def node_environment(domain: int) -> dict:
    """This process's environment with the run's domain, loopback discovery, one BLAS thread, unbuffered output."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    return env


def recorder_spec(bag_dir: Path, run_info_file: Path, settings: dict | None = None) -> NodeSpec:
    """The recorder of a run: a node like the others, started first; the run's `settings` may split its bag
    (max_bag_size, max_bag_duration: ParameterError names a bad one)."""
    from arm_recording.parameters import split_settings
    return NodeSpec("arm_recording", "recorder", "recorder", {"bag": str(bag_dir), "run_info": str(run_info_file),
                                                             **split_settings(settings or {})})


def manifest_entry(spec: NodeSpec, params_file: Path) -> dict:
    """One node of a container's manifest (arm_bringup.composed)."""
    return {"package": spec.package, "executable": spec.executable, "name": spec.name, "params": str(params_file)}


def write_params_files(specs: list[NodeSpec], folder: RunFolder) -> dict[str, Path]:
    """Every node's parameter file in the run's folder, by node name."""
    files = {}
    for spec in specs:
        files[spec.name] = folder.params_file(spec.name)
        write_params_file(files[spec.name], spec.name, spec.params)
    return files


def node_command(spec: NodeSpec, params_file: Path) -> list[str]:
    """A node alone in its process: its executable, renamed and given its parameter file, as `ros2 run` does."""
    return [str(find_executable(spec.package, spec.executable)), "--ros-args", "-r", f"__node:={spec.name}",
            "--params-file", str(params_file)]


def container_command(nodes: list[NodeSpec], params: dict[str, Path], manifest: Path) -> list[str]:
    """Several nodes in one process: `composed` with their manifest, written here. Every node's executable is
    looked up as a lone node's would be, so that a missing one stops the launch before its container starts."""
    for spec in nodes:
        find_executable(spec.package, spec.executable)
    manifest.write_text(strict_json.dumps([manifest_entry(spec, params[spec.name]) for spec in nodes], indent=2))
    return [str(find_executable("arm_bringup", "composed")), "--manifest", str(manifest)]
