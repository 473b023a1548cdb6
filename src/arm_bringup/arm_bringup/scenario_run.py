"""Run a scenario through the stack from Python: the one call the `arm run` command, a sweep's runs and a
notebook make.

    import arm_bringup
    run = arm_bringup.run("flex2-point", {"duration": 2.0, "controller": "pid_ff"})
    run.exit_code, run.out, run.report["errors"]

A bad scenario or setting raises `arm_common.errors.ArmError` (exit code 2) before any process starts; how
the run itself ended is in the returned `Run` (its exit code as `arm run` would exit, the launcher's account,
and the report when there was a step to analyse).
"""
from __future__ import annotations

import dataclasses
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path

from arm_common import run_description, scenarios, system
from arm_common.errors import EXIT_INTERRUPTED, ArmError
from arm_common.parameters import ParameterError
from arm_common.paths import bags_dir
from arm_bringup.foxglove_settings import bridge_spec
from arm_recording.parameters import split_settings
from arm_bringup.launch_error import LaunchError
from arm_bringup.launcher import launch, layout_setting
from arm_bringup.process_plan import find_executable

MAX_DOMAIN_ID = 232   # Fast DDS: a higher ROS_DOMAIN_ID gives an RTPS port above 65535


@dataclass
class Run:
    """How one run ended, and what it left."""
    scenario: str
    system: str
    out: Path                  # the bag directory (the recording, its report and plots)
    exit_code: int             # as `arm run` exits: 0 done, 3 diverged, 4 a node failed, 5 recording, 130
    message: str               # the launcher's account of the end ("run complete", "sim: diverged at ...")
    phase: str = ""            # where the run was when it ended (start-up, stepping, shutdown)
    domain: int | None = None
    wall_s: float = 0.0
    states: int = 0            # /joint_states recorded
    report: dict | None = None
    markdown: str = ""         # the report as the terminal shows it


@dataclass(frozen=True)
class Prepared:
    """A run's scenario, nodes and extra processes, checked: nothing has started yet."""
    scenario: scenarios.Scenario
    nodes: list
    viewer: object            # the Foxglove bridge's NodeSpec, or None
    layout: str
    domain: int | None        # the user's ROS_DOMAIN_ID, or None: a free one


def prepare(scenario: str, settings: dict | None = None, progress_every_s: float | None = None) -> Prepared:
    """The scenario with `settings` over its own, resolved to validated nodes; ArmError (exit 2) when bad."""
    try:
        scn = scenarios.load(scenario).with_overrides(dict(settings or {}))
        nodes = run_description.describe_run(system.resolve(scn.system, scn.settings), scn)
        if progress_every_s is not None:   # the sim's progress lines, for a progress bar
            nodes = [dataclasses.replace(n, params={**n.params, "progress_every_s": progress_every_s})
                     if n.name == "sim" else n for n in nodes]
        viewer = bridge_spec(scn.settings)   # foxglove=true: one more process, not a node of the run
        split_settings(scn.settings)         # the recorder's, checked before anything starts
        layout = layout_setting(scn.settings)
    except LaunchError as err:
        raise ArmError(str(err), err.exit_code) from err
    except (ValueError, FileNotFoundError, ParameterError) as err:
        raise ArmError(str(err)) from err
    return Prepared(scn, nodes, viewer, layout, chosen_domain())


def default_out(scn: scenarios.Scenario) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    tag = "_".join(f"{k}-{v}" for k, v in sorted(scn.overrides.items()))
    name = f"{scn.name}_{stamp}" + (f"_{tag}" if tag else "")
    return bags_dir() / re.sub(r"[^A-Za-z0-9_.=-]+", "-", name)[:150]


def checked_domain(text: str, what: str) -> int:
    """A ROS_DOMAIN_ID given as `text` by `what`; ArmError (exit 2) outside [0, MAX_DOMAIN_ID]."""
    if not text.isdigit() or not 0 <= int(text) <= MAX_DOMAIN_ID:
        raise ArmError(f"{what} = {text!r} is invalid: allowed an integer in [0, {MAX_DOMAIN_ID}]")
    return int(text)


def chosen_domain() -> int | None:
    """The user's ROS_DOMAIN_ID (ARM_ROS_DOMAIN_ID first), so that `ros2 topic echo` in their shell sees the
    run; None: pick a free one."""
    name = "ARM_ROS_DOMAIN_ID" if os.environ.get("ARM_ROS_DOMAIN_ID") else "ROS_DOMAIN_ID"
    text = os.environ.get(name, "").strip()
    if not text:
        return None
    return checked_domain(text, f"environment variable {name}")


def recorded_states(bag: Path) -> int:
    """How many /joint_states the bag's metadata.yaml counts (0: no bag, or no step recorded)."""
    import yaml
    try:
        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        return sum(t["message_count"] for t in meta["topics_with_message_count"]
                   if t["topic_metadata"]["name"] == "/joint_states")
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return 0


def check_new(out: Path) -> None:
    """ArmError (exit 2) when `out` exists: a finished run, or one still running (the launcher's claim refuses
    one not yet this far)."""
    if out.exists():
        raise ArmError(f"{out} exists already: choose another --out")


def launch_prepared(prepared: Prepared, out: Path, progress=None, on_domain=None) -> Run:
    """Start the prepared run into `out` (which must not exist) and wait for its end; no analysis."""
    scn, nodes = prepared.scenario, prepared.nodes
    check_new(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    run_info = {"scenario": scn.name, "system": scn.system, "settings": scn.settings,
                "overrides": scn.overrides, "window": list(scn.window),
                "nodes": {n.name: n.params for n in nodes}}
    launched = nodes if prepared.viewer is None else nodes[:-1] + [prepared.viewer] + nodes[-1:]   # sim last
    try:
        for node in launched:   # a user's node not built or not sourced: refused before anything is written
            find_executable(node.package, node.executable)
        result = launch(launched, out, run_info, progress=progress, layout=prepared.layout,
                        domain=prepared.domain, on_domain=on_domain)
    except LaunchError as err:
        return Run(scn.name, scn.system, out, err.exit_code, str(err))
    return Run(scn.name, scn.system, out, result.exit_code, result.message, result.phase, result.domain, result.wall_s,
               recorded_states(out))


def analysed(run: Run, plots: bool = True) -> Run:
    """The run with its report, written into its bag, when it recorded a step and was not interrupted."""
    from arm_analysis import analyze
    if not run.states or run.exit_code in (2, EXIT_INTERRUPTED):
        return run
    report, module = analyze(run.out, plots=plots, system_name=run.system)
    return dataclasses.replace(run, report=report, markdown=module.markdown(report))


def run(scenario: str, settings: dict | None = None, out=None, plots: bool = True, progress=None,
        on_domain=None) -> Run:
    """Run `scenario` with `settings` over its own into `out` (default bags/<scenario>_<time>...), then analyse
    the recording. `progress(sim_log)`: called while the sim runs; `on_domain(domain)`: once it is chosen."""
    prepared = prepare(scenario, settings)
    target = Path(out) if out else default_out(prepared.scenario)
    return analysed(launch_prepared(prepared, target, progress, on_domain), plots)
