"""The ROS launch files of arm_bringup (launch/flex2.launch.py, .xml, .yaml): the XML and YAML files include the
Python one with its arguments, and the Python one starts the nodes the scenario resolves to. No ROS launch here:
the Python file runs against stand-in `launch` modules; with a real launch_ros it is also checked for real, else
that test is skipped."""
from __future__ import annotations

import ast
import importlib.util
import json
import sys
import types
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from arm_common import run_description, scenarios, system

REPO = Path(__file__).resolve().parents[3]
SCENARIO = "flex2-point"
LAUNCH_DIR = REPO / "src" / "arm_bringup" / "launch"


def expected_nodes(overrides: dict | None = None, bag: str = f"bags/{SCENARIO}") -> list[system.NodeSpec]:
    """What `arm run flex2-point` starts (the system resolves the settings, the sim describes the run), after the
    recorder."""
    scn = scenarios.load(SCENARIO).with_overrides(overrides or {})
    recorder = system.NodeSpec("arm_recording", "recorder", "recorder", {"bag": bag})
    return [recorder] + run_description.describe_run(system.resolve(scn.system, scn.settings), scn)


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
    (emit,) = on_exit.kwargs["on_exit"](types.SimpleNamespace(returncode=0), None)
    assert emit.kind == "EmitEvent" and emit.kwargs["event"].kind == "Shutdown"
    # a node stopping on a loaded machine is given time before SIGTERM (launch's 5 s cut the recorder short)
    assert all(float(n.kwargs["sigterm_timeout"]) >= 20 for n in actions if n.kind == "Node")
    # a Ctrl-C is the user's stop: every node exits 0 then, and launch logs no [ERROR] for it
    assert all(n.kwargs["additional_env"] == {"ARM_INTERRUPTED_EXIT_CODE": "0"} for n in actions if n.kind == "Node")


@pytest.mark.parametrize("code", [3, 4, 5, 1])
def test_a_run_that_did_not_complete_fails_the_launch_naming_the_sims_code(monkeypatch, code):
    fake_launch_modules(monkeypatch)
    (handler,) = [a for a in fake_actions({}) if a.kind == "RegisterEventHandler"]
    with pytest.raises(RuntimeError, match=f"^the run did not complete: the sim exited {code} "):
        handler.args[0].kwargs["on_exit"](types.SimpleNamespace(returncode=code), None)


def test_an_existing_bag_folder_stops_the_launch_before_any_node(monkeypatch, tmp_path):
    fake_launch_modules(monkeypatch)
    (tmp_path / "mine").mkdir()
    with pytest.raises(RuntimeError, match=r"^bag = '.*mine' exists already: choose another with bag:=DIR"):
        fake_actions({"bag": str(tmp_path / "mine")})
    assert [a.kind for a in fake_actions({"bag": str(tmp_path / "new")})].count("Node") == 6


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
