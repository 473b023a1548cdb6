"""The ways to start the stack without `arm run`: compose.yaml + Dockerfile, the generated parameter files,
and the ROS launch files. No Docker and no ROS launch here: the files are checked against what the
packages install and what `stacks.resolve` gives (the Python launch file runs against stand-in `launch`
modules; with a real launch_ros it is also checked for real, else that test is skipped).
"""
from __future__ import annotations

import ast
import json
import importlib.util
import re
import shlex
import sys
import types
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from arm_bringup import params_export
from arm_common import run_description, scenarios, system
from arm_bringup.launcher import write_params_file

REPO = Path(__file__).resolve().parents[2]
SCENARIO = "flex2-point"
PARAMS_DIR = REPO / "src" / "arm_bringup" / "params" / SCENARIO
LAUNCH_DIR = REPO / "src" / "arm_bringup" / "launch"


def expected_nodes(overrides: dict | None = None, bag: str = f"bags/{SCENARIO}") -> list[system.NodeSpec]:
    """What `arm run flex2-point` starts (stacks.resolve, the sim describing the run), plus the recorder."""
    scn = scenarios.load(SCENARIO).with_overrides(overrides or {})
    recorder = system.NodeSpec("arm_recording", "recorder", "recorder", {"bag": bag})
    return [recorder] + run_description.describe_run(system.resolve(scn.system, scn.settings), scn)


def installed_executables() -> set[tuple[str, str]]:
    """(package, executable) of every console_script in src/*/setup.py: what colcon installs to lib/<pkg>/."""
    out = set()
    for setup_py in sorted((REPO / "src").glob("*/setup.py")):
        tree = ast.parse(setup_py.read_text())
        consts = {t.id: n.value.value for n in tree.body if isinstance(n, ast.Assign)
                  for t in n.targets if isinstance(t, ast.Name) and isinstance(n.value, ast.Constant)}
        call = next(n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "setup")
        kw = {k.arg: k.value for k in call.keywords}
        name = kw["name"]
        package = name.value if isinstance(name, ast.Constant) else consts[name.id]
        assert package == setup_py.parent.name
        entry_points = ast.literal_eval(kw["entry_points"]) if "entry_points" in kw else {}
        for script in entry_points.get("console_scripts", []):
            out.add((package, script.split("=")[0].strip()))
    return out


def test_the_expected_nodes_are_the_flex2_point_stack():
    names = [n.name for n in expected_nodes()]
    assert names == ["recorder", "reference", "lqr_pid", "feedforward", "current_driver", "sim"]
    assert {(n.package, n.executable) for n in expected_nodes()} <= installed_executables()


# --- parameter files -----------------------------------------------------------------------------------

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


def test_committed_params_files_are_what_export_generates_now(tmp_path):
    """Regenerate with: python -m arm_bringup.params_export flex2-point src/arm_bringup/params/flex2-point"""
    generated = {p.name: p.read_text() for p in params_export.export(SCENARIO, tmp_path)}
    committed = {p.name: p.read_text() for p in sorted(PARAMS_DIR.glob("*.yaml"))}
    assert sorted(committed) == sorted(generated)
    for name, text in generated.items():
        assert committed[name] == text, f"{PARAMS_DIR / name} is stale: regenerate it"


# --- compose.yaml and the Dockerfile ----------------------------------------------------------------------

def compose() -> dict:
    return yaml.safe_load((REPO / "compose.yaml").read_text())


def service_command(service: dict) -> list[str]:
    """The node's argv: the part after `exec` of `bash -c '<env setup> && exec <exe> <args>'`."""
    command = service["command"]
    command = shlex.split(command) if isinstance(command, str) else list(command)
    assert command[:2] == ["bash", "-c"], command
    script = command[2]
    assert 'eval "$$(./arm env)"' in script, "the node must run with the environment of ./arm env"
    return shlex.split(script.split("&& exec ", 1)[1])


def test_compose_has_one_service_per_node_plus_the_recorder():
    assert list(compose()["services"]) == [n.name for n in expected_nodes()]


def test_every_service_runs_an_installed_executable_with_its_generated_params():
    installed = installed_executables()
    nodes = {n.name: n for n in expected_nodes()}
    for name, service in compose()["services"].items():
        argv = service_command(service)
        m = re.fullmatch(r"ros2_ws/install/(\w+)/lib/(\w+)/(\w+)", argv[0])
        assert m and m[1] == m[2], f"{name}: {argv[0]} is not ros2_ws/install/<pkg>/lib/<pkg>/<exe>"
        package, executable = m[2], m[3]
        assert (package, executable) in installed, f"{name}: no package installs {package}/{executable}"
        assert (package, executable) == (nodes[name].package, nodes[name].executable)
        params = f"src/arm_bringup/params/{SCENARIO}/{name}.yaml"
        assert argv[1:] == ["--ros-args", "-r", f"__node:={name}", "--params-file", params]
        assert (REPO / params).is_file()


def test_services_share_host_network_ipc_domain_and_bags():
    services = compose()["services"]
    domains = set()
    for name, s in services.items():
        assert s["network_mode"] == "host", name
        assert s["ipc"] == "host", name
        assert s["init"] is True, name
        env = s["environment"]
        env = dict(e.split("=", 1) for e in env) if isinstance(env, list) else env
        assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST", name
        domains.add(str(env["ROS_DOMAIN_ID"]))
        assert re.fullmatch(r"\$\{ROS_DOMAIN_ID:-\d+\}", str(env["ROS_DOMAIN_ID"])), name
        workdir = s["working_dir"]
        assert f"./bags:{workdir}/bags" in s["volumes"], f"{name}: bags/ is not mounted"
        assert s["build"] in (".", {"context": "."}) and s["image"] == services["sim"]["image"], name
    assert len(domains) == 1


def test_dockerfile_installs_the_project_the_way_the_readme_does():
    readme = (REPO / "README.md").read_text()
    assert "./arm" in readme and "./arm build" in readme
    lines = [ln.strip() for ln in (REPO / "Dockerfile").read_text().splitlines()]
    runs = [ln[len("RUN "):].strip() for ln in lines if ln.startswith("RUN ")]
    assert runs == ["./arm build"], runs
    workdir = next(ln.split()[1] for ln in lines if ln.startswith("WORKDIR "))
    assert workdir == compose()["services"]["sim"]["working_dir"]
    assert "COPY . ." in lines
    assert "python:3.11" in next(ln for ln in lines if ln.startswith("FROM "))
    ignored = (REPO / ".dockerignore").read_text().split()
    assert {".venv", "ros2_ws/build", "ros2_ws/install", "bags"} <= set(ignored)


# --- launch files --------------------------------------------------------------------------------------------

LAUNCH_ARGUMENTS = {"scenario": SCENARIO, "set": "", "bag": ""}
INCLUDED = "$(find-pkg-share arm_bringup)/launch/flex2.launch.py"


def test_xml_launch_takes_the_python_files_arguments_and_includes_it():
    root = ET.parse(LAUNCH_DIR / "flex2.launch.xml").getroot()
    assert root.tag == "launch"
    assert {a.get("name"): a.get("default") for a in root.findall("arg")} == LAUNCH_ARGUMENTS
    (include,) = root.findall("include")
    assert include.get("file") == INCLUDED
    assert {a.get("name"): a.get("value") for a in include.findall("arg")} == {
        name: f"$(var {name})" for name in LAUNCH_ARGUMENTS}


def test_yaml_launch_is_the_twin_of_the_xml():
    entries = yaml.safe_load((LAUNCH_DIR / "flex2.launch.yaml").read_text())["launch"]
    args = {e["arg"]["name"]: e["arg"]["default"] for e in entries if "arg" in e}
    assert args == LAUNCH_ARGUMENTS
    (include,) = [e["include"] for e in entries if "include" in e]
    assert include["file"] == INCLUDED
    assert {a["name"]: a["value"] for a in include["arg"]} == {name: f"$(var {name})" for name in LAUNCH_ARGUMENTS}


def load_launch_file():
    path = LAUNCH_DIR / "flex2.launch.py"
    spec = importlib.util.spec_from_file_location("arm_flex2_launch", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_python_launch_file_is_valid_python():
    source = (LAUNCH_DIR / "flex2.launch.py").read_text()
    tree = ast.parse(source)
    assert "generate_launch_description" in {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}


def fake_launch_modules(monkeypatch):
    """Stand-ins for launch / launch_ros with the few names the launch file uses, recording the calls."""
    def record(kind):
        def init(self, *args, **kwargs):
            self.kind, self.args, self.kwargs = kind, args, kwargs
        return type(kind, (), {"__init__": init})

    class LaunchConfiguration:
        def __init__(self, name):
            self.name = name

        def perform(self, context):
            return context.launch_configurations[self.name]

    mods = {name: types.ModuleType(name) for name in
            ("launch", "launch.actions", "launch.event_handlers", "launch.events", "launch.substitutions",
             "launch_ros", "launch_ros.actions", "launch_ros.parameter_descriptions")}
    mods["launch"].LaunchDescription = record("LaunchDescription")
    for name in ("DeclareLaunchArgument", "OpaqueFunction", "EmitEvent", "RegisterEventHandler"):
        setattr(mods["launch.actions"], name, record(name))
    mods["launch.event_handlers"].OnProcessExit = record("OnProcessExit")
    mods["launch.events"].Shutdown = record("Shutdown")
    mods["launch.substitutions"].LaunchConfiguration = LaunchConfiguration
    mods["launch_ros.actions"].Node = record("Node")
    mods["launch_ros.parameter_descriptions"].ParameterValue = record("ParameterValue")
    for name, mod in mods.items():
        monkeypatch.setitem(sys.modules, name, mod)


def fake_actions(launch_configurations: dict) -> list:
    description = load_launch_file().generate_launch_description()
    actions = description.args[0]
    defaults = {a.args[0]: a.kwargs["default_value"] for a in actions if a.kind == "DeclareLaunchArgument"}
    assert defaults == {"scenario": SCENARIO, "set": "", "bag": ""}
    opaque = [a for a in actions if a.kind == "OpaqueFunction"]
    assert len(opaque) == 1
    context = types.SimpleNamespace(launch_configurations={**defaults, **launch_configurations})
    return opaque[0].kwargs["function"](context)


def fake_nodes(launch_configurations: dict) -> list:
    return [a for a in fake_actions(launch_configurations) if a.kind == "Node"]


def plain_parameters(node) -> dict:
    """A fake Node's parameter dict with each ParameterValue(value, value_type=str) read back."""
    (params,) = node.kwargs["parameters"]
    for value in params.values():
        if getattr(value, "kind", "") == "ParameterValue":
            assert value.kwargs == {"value_type": str} and isinstance(value.args[0], str)
    return {k: v.args[0] if getattr(v, "kind", "") == "ParameterValue" else v for k, v in params.items()}


def test_python_launch_file_starts_the_resolved_nodes(monkeypatch):
    fake_launch_modules(monkeypatch)
    nodes = fake_nodes({})
    assert [(n.kwargs["package"], n.kwargs["executable"], n.kwargs["name"], plain_parameters(n))
            for n in nodes] == [(s.package, s.executable, s.name, s.params) for s in expected_nodes()]


def test_python_launch_file_shuts_down_when_the_sim_exits(monkeypatch):
    fake_launch_modules(monkeypatch)
    actions = fake_actions({})
    handlers = [a for a in actions if a.kind == "RegisterEventHandler"]
    assert len(handlers) == 1
    (on_exit,) = handlers[0].args
    assert on_exit.kind == "OnProcessExit" and on_exit.kwargs["target_action"].kwargs["name"] == "sim"
    (emit,) = on_exit.kwargs["on_exit"]
    assert emit.kind == "EmitEvent" and emit.kwargs["event"].kind == "Shutdown"
    # a node stopping on a loaded machine is given time before SIGTERM (launch's 5 s cut the recorder short)
    assert all(float(n.kwargs["sigterm_timeout"]) >= 20 for n in actions if n.kind == "Node")


def test_python_launch_file_takes_the_set_and_bag_arguments(monkeypatch):
    fake_launch_modules(monkeypatch)
    nodes = fake_nodes({"set": "controller=pd Ts=0.0005", "bag": "bags/mine"})
    want = [(s.name, s.params) for s in expected_nodes({"controller": "pd", "Ts": 0.0005}, bag="bags/mine")]
    assert [(n.kwargs["name"], plain_parameters(n)) for n in nodes] == want
    sim = plain_parameters(nodes[-1])
    assert sim["scenario"] == SCENARIO and sim["window"] == [15.0, 20.0]
    assert json.loads(sim["run_settings"])["controller"] == "pd"
    with pytest.raises(ValueError, match="'Ts'"):
        fake_nodes({"set": "Ts=-1"})


def import_ros_package(name):
    """The ROS package `name`, or a skip. A bare importorskip is not enough: a folder of that name on the path (our
    ros2_ws/build/arm_bringup/launch) imports as an empty namespace package, which has no __file__."""
    module = pytest.importorskip(name)
    if getattr(module, "__file__", None) is None:
        pytest.skip(f"{name} is not installed (only a namespace package: {list(module.__path__)})")
    return module


def test_import_ros_package_skips_on_a_namespace_package(tmp_path, monkeypatch):
    (tmp_path / "arm_no_such_ros_pkg").mkdir()
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(pytest.skip.Exception, match="namespace package"):
        import_ros_package("arm_no_such_ros_pkg")
    assert import_ros_package("yaml") is yaml


def test_python_launch_file_with_real_launch_ros():
    """Only where launch_ros is installed (a full ROS 2 install); not installable from PyPI."""
    import_ros_package("launch")
    import_ros_package("launch_ros")
    from launch import LaunchContext, LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    from launch_ros.actions import Node

    description = load_launch_file().generate_launch_description()
    assert isinstance(description, LaunchDescription)
    context = LaunchContext()
    nodes = []
    for entity in description.entities:
        if isinstance(entity, DeclareLaunchArgument):
            entity.visit(context)
        elif isinstance(entity, OpaqueFunction):
            nodes = [n for n in entity.visit(context) if isinstance(n, Node)]
    expected = expected_nodes()
    assert [(n.node_package, n.node_executable) for n in nodes] == [(s.package, s.executable) for s in expected]
    for node, spec in zip(nodes, expected):
        node._perform_substitutions(context)
        assert node.node_name.endswith(f"/{spec.name}")
        files = [arg for arg, is_file in node._Node__expanded_parameter_arguments if is_file]
        assert len(files) == 1
        # launch_ros dumps arrays as !!python/tuple (rcl's parser reads them as sequences)
        data = yaml.load(Path(files[0]).read_text(), Loader=yaml.FullLoader)
        assert len(data) == 1 and next(iter(data)) in ("/**", node.node_name)
        written = data[next(iter(data))]["ros__parameters"]
        params = {k: list(v) if isinstance(v, tuple) else v for k, v in written.items()}
        assert params == spec.params
