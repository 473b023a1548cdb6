"""What the run server loads once for its forked containers (arm_bringup.warm_containers): every registered
system warms, and one that cannot only makes its runs start cold, said in a sentence."""
import types

import pytest

pytest.importorskip("rclpy")
from arm_bringup import warm_containers  # noqa: E402 - it imports the container and rclpy's executor


def test_every_registered_system_warms_in_the_run_server():
    assert warm_containers.warm() == []


def test_a_system_that_cannot_be_warmed_is_named_and_one_without_conformance_is_passed_over(monkeypatch):
    def broken(settings):
        print("a plan's summary", flush=True)     # what a resolution says of itself stays out of the server's log
        raise RuntimeError("no plant")
    systems = {"good": types.SimpleNamespace(conformance=None),
               "bad": types.SimpleNamespace(conformance=types.SimpleNamespace(scenario="flex2-point",
                                                                            settings={"duration": 0.1}),
                                            resolve=broken)}
    scenario = warm_containers.load("flex2-point")
    monkeypatch.setattr(warm_containers, "load", lambda name: scenario)
    monkeypatch.setattr(warm_containers.system, "registry", lambda: systems)
    assert warm_containers.warm() == ["system 'bad' was not warmed (RuntimeError: no plant): its runs start cold"]


def test_warming_builds_each_nodes_factory_and_the_plant_of_the_sim(monkeypatch):
    made, plants = [], []
    sim = types.SimpleNamespace(package="arm_sim", executable="sim", params={"Ts": 0.001})
    ctl = types.SimpleNamespace(package="arm_control", executable="lqr_pid", params={})
    chosen = types.SimpleNamespace(resolve=lambda settings: [ctl, sim], make_plant=plants.append)
    monkeypatch.setattr(warm_containers.system, "node_factory", lambda package, executable: made.append(
        (package, executable)))
    warm_containers._warm_system(chosen, {"duration": 0.1})
    assert made == [("arm_control", "lqr_pid"), ("arm_sim", "sim")] and plants == [{"Ts": 0.001}]
