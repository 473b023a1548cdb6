"""Naming the systems imports none of them, and a run of one imports no other (arm_common.system): each process
of a run pays only for its own system's code."""
import json
import os
import subprocess
import sys

import pytest

CHILD = """
import json, sys
from arm_common import system
names = system.names()
SYSTEMS = tuple(f"arm_{n}.system" for n in ("flex1", "flex2", "rrr", "rpp"))
before = sorted(m for m in sys.modules if m in SYSTEMS)
flex2 = system.get("flex2")
after = sorted(m for m in sys.modules if m in SYSTEMS)
print(json.dumps({"names": names, "before": before, "after": after, "system": flex2.name,
                  "heavy": sorted(m for m in ("scipy.optimize", "scipy.linalg", "control", "numba") if m in sys.modules)}))
"""


def test_naming_the_systems_loads_none_and_getting_one_loads_it_alone():
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    out = json.loads(subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True,
                                    check=True).stdout)
    assert {"flex2", "rrr", "rpp", "flex1"} <= set(out["names"])
    assert out["before"] == []
    assert out["after"] == ["arm_flex2.system"] and out["system"] == "flex2"
    assert out["heavy"] == []


def test_every_registered_system_loads_and_an_unknown_one_is_named():
    from arm_common import system
    assert list(system.registry()) == list(system.names())
    with pytest.raises(system.UnknownSystem, match="'nonexistent'.*installed: .*flex2"):
        system.get("nonexistent")


def test_the_group_is_arm_systems_and_the_names_come_sorted():
    from arm_common import system
    assert system.ENTRY_POINT_GROUP == "arm.systems"
    assert list(system.names()) == sorted(system.names()) and {"flex1", "flex2", "rpp", "rrr"} <= set(system.names())


def test_an_import_path_names_a_module_or_an_attribute_of_one():
    from arm_common import parameters, system
    assert system.load_path("arm_common.parameters") is parameters
    assert system.load_path("arm_common.parameters:MIN_TS") == 1e-9


class EntryPoint:
    """An `arm.systems` entry point of a package `pkg`, loading `obj` (or raising it)."""

    def __init__(self, name, value, obj):
        self.name, self.value, self._obj = name, value, obj
        self.dist = type("Dist", (), {"name": "pkg"})()

    def load(self):
        if isinstance(self._obj, Exception):
            raise self._obj
        return self._obj


def test_an_entry_point_that_is_not_a_system_of_its_name_is_refused(monkeypatch):
    from arm_common import system
    flex1 = system.get("flex1")
    for ep in (EntryPoint("mine", "pkg.mod:THING", object()), EntryPoint("mine", "arm_flex1.system:SYSTEM", flex1)):
        monkeypatch.setattr(system, "_entry_points", lambda: {"mine": ep})
        with pytest.raises(system.BrokenSystem) as err:
            system._loaded.__wrapped__("mine")
        assert str(err.value) == (f"system 'mine' (entry point {ep.value} of package pkg) is not a System named "
                                  "'mine'")
    monkeypatch.setattr(system, "_entry_points", lambda: {"flex1": EntryPoint("flex1", "x", flex1)})
    assert system._loaded.__wrapped__("flex1") is flex1


def test_a_package_that_does_not_load_is_named_in_one_line_and_leaves_the_others_usable(monkeypatch):
    from arm_common import system
    flex1 = system.get("flex1")
    broken = EntryPoint("mine", "my_arm.system:SYSTEM", ModuleNotFoundError("No module named 'my_arm'"))
    monkeypatch.setattr(system, "_entry_points", lambda: {"flex1": EntryPoint("flex1", "x", flex1), "mine": broken})
    monkeypatch.setattr(system, "_loaded", system._loaded.__wrapped__)
    with pytest.raises(system.BrokenSystem) as err:
        system.get("mine")
    said = ("system 'mine' (entry point my_arm.system:SYSTEM of package pkg) does not load: "
            "ModuleNotFoundError: No module named 'my_arm'")
    assert str(err.value) == said and isinstance(err.value, ValueError)
    warnings = []
    assert system.loadable(warnings.append) == {"flex1": flex1} and warnings == [said]
    assert system.loadable() == {"flex1": flex1}


def test_a_recording_without_metadata_is_recognised_by_its_joint_names_when_that_decides():
    from arm_common import system
    assert system.by_joint_names(["motor2", "link1", "motor1", "link2"]).name == "flex2"
    assert system.by_joint_names(["link", "motor", "extra"]).name == "flex1"
    # rrr and rpp both name their joints joint1..joint3: that does not decide.
    assert system.by_joint_names(["joint1", "joint2", "joint3"]) is None
    assert system.by_joint_names(["link1"]) is None and system.by_joint_names([]) is None
    assert system.by_joint_names(["link", "motor", "link1", "link2", "motor1", "motor2"]).name == "flex2"   # larger


def test_every_systems_sweeps_by_name():
    from arm_common import system
    sweeps = system.sweeps()
    assert sweeps["flex1-weights"] == "arm_flex1.study:SWEEP" and sweeps["rpp-compare"] == "arm_rpp.study:SWEEP"
    assert len(sweeps) == sum(len(s.sweeps) for s in system.registry().values())


def test_resolve_drops_the_launch_settings_and_validates_every_node():
    from arm_common import system
    from arm_common.parameters import ParameterError
    assert system.LAUNCH_SETTINGS == ("compose", "layout", "foxglove", "foxglove_host", "foxglove_port",
                                      "max_bag_size", "max_bag_duration")
    nodes = system.resolve("flex1", {"setpoint": 0.5, "layout": "composed", "compose": True, "foxglove": True,
                                     "foxglove_host": "h", "foxglove_port": 1, "max_bag_size": 10,
                                     "max_bag_duration": 1.0})
    assert [n.name for n in nodes] == ["flex1_controller", "current_driver", "sim"]
    controller = nodes[0]
    assert controller.params["setpoint"] == 0.5 and controller.params["R"] == 1.0   # validated: defaults in
    with pytest.raises(ParameterError, match="'setpoint'"):
        system.resolve("flex1", {"setpoint": 9.0})


def test_a_systems_plant_figure_and_twin_come_from_its_fields():
    from dataclasses import replace
    from arm_common import system
    flex1 = system.get("flex1")
    sim = next(n for n in flex1.resolve({"duration": 0.02, "Ts": 0.01}) if n.name == "sim").params
    plant = flex1.make_plant(sim)
    assert plant.joint_names == ("link", "motor") and plant.initial_state().tolist() == [0.0] * 4
    assert flex1.figure_function(sim)([0.0, 0.0]).chain.shape == (2, 3)
    assert replace(flex1, geometry="").figure_function(sim) is None
    run = system.simulate("flex1", {"duration": 0.02, "Ts": 0.01})
    assert run.t.tolist() == [0.0, 0.01, 0.02] and run.x.shape == (3, 4)


def test_the_node_class_behind_an_executable_is_its_mains_node_factory():
    from arm_common import system
    from arm_sim.sim_node import SimNode
    assert system.node_factory("arm_sim", "sim") is SimNode
    with pytest.raises(LookupError, match="package 'arm_sim' has no executable 'nope'"):
        system.node_factory("arm_sim", "nope")
    with pytest.raises(LookupError, match=r"arm_bringup/arm: its main has no node_factory \(make it with main_for\)"):
        system.node_factory("arm_bringup", "arm")


def test_a_systems_records_are_immutable_and_its_optional_fields_empty():
    import dataclasses
    from arm_common.system import Conformance, NodeSpec, System
    spec = NodeSpec("arm_sim", "sim", "sim", {"Ts": 0.01})
    assert spec.schema == ()
    arm = System("toy", "a toy", ("q",), "p:plant", "p:PARAMS", "p:nodes", "p:twin", "p.report", "p")
    assert (arm.sweeps, arm.conformance, arm.geometry, arm.control) == ({}, None, "", "")
    assert Conformance("toy-step").settings == {} and Conformance("toy-step").realtime_settings == {}
    for record, field in ((spec, "name"), (arm, "name"), (Conformance("toy-step"), "scenario")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(record, field, "other")
