"""Every registered system, in every process layout and clock: its short conformance scenario runs to the end,
its recording opens with rosbags, and in lockstep its /joint_states equal the twin bit for bit.

A system is in this suite by being registered (`arm.systems`) with a `conformance` (arm_common.system).
"""
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from arm_bringup import composed, layout
from arm_bringup.launcher import launch, manifest_entry, recorder_spec, write_params_file
from arm_common import scenarios, system

from stack_helpers import REPO, recorded_joint_states, topic_counts, twin_joint_states
from injector import wait_until

SYSTEMS = list(system.registry())
LAYOUTS = ("distributed", "composed", "groups")
CLOCKS = ("lockstep", "realtime")


def conformance(name: str) -> system.Conformance:
    found = system.get(name).conformance
    assert found is not None, f"system {name!r} declares no conformance scenario (System.conformance)"
    return found


def overrides(name: str, clock: str) -> dict:
    c = conformance(name)
    return {**c.settings, **(c.realtime_settings if clock == "realtime" else {}), "clock": clock}


def grouping(names: list[str]) -> str:
    """A container layout of every kind: the recorder with the first node, the nodes between in one container,
    the sim with the node that drives it (a system of three nodes leaves the middle group out)."""
    first, middle, last = names[1], names[2:-2], names[-2:]
    return ",".join(["recorder+" + first] + (["+".join(middle)] if middle else []) + ["+".join(last)])


def plain(value):
    """A parameter value as a comparable Python value (array parameters come back as array('d'))."""
    return value if isinstance(value, (str, bool, int, float)) else list(value)


@pytest.mark.parametrize("name", SYSTEMS)
def test_every_node_builds_in_one_process_as_a_container_builds_it(name, tmp_path, free_domain, monkeypatch):
    """The composed construction path: node_factory(...)(cli_args=[...]) for each node of the scenario, with its
    parameter file; each node has its name and the parameters it was given."""
    import rclpy
    import rclpy.context
    import rclpy.signals
    c = conformance(name)
    settings = scenarios.load(c.scenario).with_overrides(c.settings).settings
    run_info = tmp_path / "run_info.json"
    specs = system.resolve(name, settings)
    run_info.write_text(json.dumps({"nodes": {n.name: n.params for n in specs}}))
    specs = [recorder_spec(tmp_path / "bag", run_info)] + specs
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=free_domain, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    built = []
    try:
        for spec in specs:
            params = tmp_path / f"{spec.name}.yaml"
            write_params_file(params, spec.name, spec.params)
            built.append(composed.build_node(manifest_entry(spec, params), alone=False, context=context))
        for spec, node in zip(specs, built):
            assert node.get_name() == spec.name
            given = {k: plain(node.get_parameter(k).value) for k in spec.params}
            assert given == {k: plain(v) for k, v in spec.params.items()}, spec.name
    finally:
        for node in built:
            if node.get_name() == "recorder":
                node.close()       # the bag of no messages must still be a valid recording (conftest checks it)
            node.destroy_node()
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize("clock", CLOCKS)
@pytest.mark.parametrize("layout_kind", LAYOUTS)
@pytest.mark.parametrize("name", SYSTEMS)
def test_conformance_scenario_runs_in_every_layout_and_clock(name, layout_kind, clock, bags):
    """The launcher as `arm run` calls it (in this process: the test needs the nodes for the twin anyway)."""
    c = conformance(name)
    scenario = scenarios.load(c.scenario).with_overrides(overrides(name, clock))
    nodes = system.resolve(name, scenario.settings)
    names = ["recorder"] + [n.name for n in nodes]
    chosen = grouping(names) if layout_kind == "groups" else layout_kind
    out = bags / "run"
    run_info = {"scenario": scenario.name, "system": name, "settings": scenario.settings,
                "nodes": {n.name: n.params for n in nodes}}
    result = launch(nodes, out, run_info, layout=chosen)
    assert result.exit_code == 0, f"{result.message}\n" + "\n".join(
        f"--- {log.name}\n{log.read_text()[-2000:]}" for log in (out / "run" / "logs").iterdir())
    # One process per group, each with its log and its resources (the recording is checked by conftest).
    processes = {layout.process_name(g, names) for g in layout.plan(chosen, [(n, "") for n in names])}
    assert set(json.loads((out / "run" / "pids.json").read_text())) == processes
    assert {p.stem for p in (out / "run" / "logs").iterdir()} == processes
    assert set(json.loads((out / "run" / "resources.json").read_text())["exit_codes"]) == processes

    states = recorded_joint_states(out)
    sim = nodes[-1].params
    steps = round(sim["duration"] / sim["Ts"])
    assert np.array_equal(states.stamps_ns, np.arange(steps + 1) * round(sim["Ts"] * 1e9))
    if clock == "realtime":
        # Every step reached the recording (how late its command was is the report's business, not a test's).
        assert topic_counts(out)["/arm/loop_timing"] == steps
    else:
        joints, stamps, position, velocity = twin_joint_states(name, nodes)
        assert states.names == joints and np.array_equal(states.stamps_ns, stamps)
        assert np.array_equal(states.position, position) and np.array_equal(states.velocity, velocity)


@pytest.mark.parametrize("layout_kind", ("composed", "groups"))
def test_sigint_to_the_launcher_stops_every_container_and_closes_the_bag(layout_kind, bags):
    """A container's lockstep loop never leaves its executor idle, so the signal must reach it another way (the
    distributed layout's own test is in test_faults)."""
    c = conformance("flex2")
    settings = {**c.settings, "duration": 60}
    names = ["recorder"] + [n.name for n in system.resolve("flex2", scenarios.load(c.scenario).with_overrides(
        settings).settings)]
    chosen = grouping(names) if layout_kind == "groups" else layout_kind
    sim_process = next(layout.process_name(g, names) for g in layout.plan(chosen, [(n, "") for n in names])
                       if "sim" in g)
    out = bags / "sigint"
    sets = [arg for k, v in {**settings, "layout": chosen}.items() for arg in ("--set", f"{k}={v}")]
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "run", c.scenario, *sets, "--no-plots",
                             "--out", str(out)], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    work = bags / ".sigint.run"

    def stepping():
        log = work / "logs" / f"{sim_process}.log"
        return (work / "pids.json").exists() and log.exists() and "progress " in log.read_text(errors="replace")
    wait_until(stepping, timeout=120, what="the run to step")
    pids = json.loads((work / "pids.json").read_text())
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    for pid in pids.values():
        assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z"
    # The recorder closed the bag itself: nothing had to be reindexed (conftest reads the bag with rosbags).
    assert (out / "metadata.yaml").exists() and not list(out.glob("*.truncated")), stderr
