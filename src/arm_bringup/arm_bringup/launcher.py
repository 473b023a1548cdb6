"""The launcher: the nodes of a run as OS processes, the way `ros2 run` starts them, from start to account.

Each run gets a free ROS_DOMAIN_ID (arm_bringup.domain_lease) and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, each
node a ROS 2 parameter file (arm_bringup.process_plan). The `layout` (arm_bringup.layout) says which nodes share
a process: a node alone runs its own executable, several run in a `composed` container (arm_bringup.composed)
that reads a manifest of them. Each process has its own process group and a log file in the run's folder
(arm_bringup.run_folder), and is in pids.json and resources.json. The recorder's process starts first and the
simulator's last.

While the sim runs, the end of any process wakes the launcher at once (arm_bringup.process_watch): one that ends
before the run does ends it (exit 4; 5 for the recorder), named with how it ended, the phase and the last lines
of its log; a hung one is found by the time-outs of its phase. Then, and when the run ends well, the rest is
stopped in order (arm_bringup.ordered_stop), and the bag is checked (arm_bringup.recording_check: after a good
run it must hold the sim's final status, else exit 5). SIGINT, SIGTERM or SIGHUP (its terminal closed) to the
launcher stop the run the same way (exit 130); a second one kills every process at once.

Every process dies with the launcher however the launcher dies (arm_common.launcher_death: the parent-death
signal and a watch of the launcher's pidfd), and holds the run's ROS_DOMAIN_ID lease (its lock file's
descriptor, inherited) for as long as it lives: a run that starts while a killed one's processes are still
ending never gets their domain.
"""
from __future__ import annotations

import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

from arm_bringup import container_fork
from arm_bringup import layout as process_layout
from arm_bringup.domain_lease import DomainLease
from arm_bringup.launch_error import LaunchError
from arm_bringup.ordered_stop import stop_in_order
from arm_bringup.out_claim import OutClaim
from arm_bringup.process_plan import (container_command, find_executable, manifest_entry, node_command,
                                      node_environment, recorder_spec, write_params_file, write_params_files)
from arm_bringup.process_watch import SHUTDOWN, SimLog, watch_run
from arm_bringup.recording_check import check_recording
from arm_bringup.run_folder import RunFolder
from arm_bringup.run_process import RunProcess, kill_all
from arm_common.errors import EXIT_BAD_INPUT, EXIT_CODE_FILE_VARIABLE
from arm_common.launcher_death import arm_in_child, launcher_environment
from arm_common.system import NodeSpec
from arm_common.terminal import leave_terminal

# Also the names other code takes from here: how a run's processes are planned and leased.
__all__ = ["DomainLease", "LaunchError", "LaunchResult", "find_executable", "launch", "layout_setting",
           "manifest_entry", "node_environment", "recorder_spec", "write_params_file"]


@dataclass
class LaunchResult:
    """How a launched run ended, and what its processes used."""
    exit_code: int
    domain: int
    wall_s: float
    node_exit_codes: dict = field(default_factory=dict)
    message: str = ""
    peak_rss_kb: dict = field(default_factory=dict)
    cpu_s: dict = field(default_factory=dict)
    phase: str = ""          # where the run was when it ended (arm_bringup.process_watch)
    step: int = 0            # the last step the sim announced, of `steps`
    steps: int = 0


def layout_setting(settings: dict) -> str:
    """The run's `layout` (or its alias `compose`) from its settings; LaunchError (exit 2) when invalid."""
    try:
        return process_layout.layout_setting(settings)
    except process_layout.LayoutError as err:
        raise LaunchError(str(err), EXIT_BAD_INPUT) from err


def launch(nodes: list[NodeSpec], bag_dir: Path, run_info: dict, progress=None,
           domain: int | None = None, layout: str = "distributed", on_domain=None) -> LaunchResult:
    """Run the stack to completion into `bag_dir`, which no other run may hold or have made.

    Parameters
    ----------
    nodes : list of NodeSpec
        The run's nodes, validated, the sim last; the recorder is added first.
    run_info : dict
        What the recording says of itself (its `arm_run` record), with the domain and layout added.
    progress : callable, optional
        `progress(sim_log)`, called while the simulator runs.
    domain : int, optional
        That ROS_DOMAIN_ID exactly (the user's); else a free one.
    layout : str
        Which nodes share a process (arm_bringup.layout), checked before anything starts.
    on_domain : callable, optional
        `on_domain(domain)`, once the run's ROS_DOMAIN_ID is chosen, before any node starts.
    """
    claim = OutClaim(Path(bag_dir))
    try:
        return _launch_claimed(nodes, Path(bag_dir), run_info, progress, domain, layout, on_domain)
    finally:
        claim.release()


def _launch_claimed(nodes, bag_dir: Path, run_info: dict, progress, domain, layout, on_domain) -> LaunchResult:
    folder = RunFolder(bag_dir)
    order = [recorder_spec(bag_dir, folder.path / "run_info.json", run_info.get("settings", {}))] + nodes
    try:
        groups = process_layout.plan(layout, [(n.name, n.package) for n in order])
    except process_layout.LayoutError as err:
        raise LaunchError(str(err), EXIT_BAD_INPUT) from err
    folder.create()
    lease = DomainLease(domain, exact=domain is not None)
    if on_domain is not None:
        on_domain(lease.domain)
    folder.write_json("run_info.json", {**run_info, "ros_domain_id": lease.domain, "layout": layout}, indent=2)
    procs: list[RunProcess] = []
    try:
        with InterruptSignals() as interrupted:
            try:
                return _run(order, groups, folder, lease, procs, interrupted, progress)
            finally:
                kill_all(procs)
    finally:
        lease.release()
        folder.move_into_bag()


class InterruptSignals:
    """SIGINT, SIGTERM and SIGHUP noted (the list `with` gives) rather than raised while a run is launched: the
    launcher stops the run in order on the first, and kills it at once on the second."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def __enter__(self) -> list:
        self.seen: list[int] = []
        self._old = {s: signal.signal(s, self._on_signal) for s in self.SIGNALS}
        return self.seen

    def _on_signal(self, signum, frame) -> None:
        if signum == signal.SIGHUP:
            leave_terminal()
        self.seen.append(signum)

    def __exit__(self, *exc) -> None:
        for s, handler in self._old.items():
            signal.signal(s, handler)


def _run(order: list[NodeSpec], groups, folder: RunFolder, lease: DomainLease, procs: list, interrupted: list,
         progress) -> LaunchResult:
    """Start the processes into `procs`, watch them until the run ends, stop them, check the bag."""
    t0, domain = time.monotonic(), lease.domain
    _start_processes(order, groups, folder, launcher_environment(node_environment(domain)), procs, lease.fd)
    folder.write_json("pids.json", {p.name: p.popen.pid for p in procs})
    sim = next(p for p in procs if order[-1].name in p.nodes)
    rec = next(p for p in procs if order[0].name in p.nodes)
    code, message, sim_log = watch_run(procs, sim, rec, interrupted, progress,
                                       float(order[-1].params.get("start_timeout_s", 60.0)))
    # When the launcher knew how the run ends (benchmarks/fault_matrix.py reads the detection time from it).
    folder.write_json("supervision.json", {"noticed_at": time.time(), "code": code, "phase": sim_log.phase,
                                           "message": message, "sim_end_read_at": sim_log.end_seen_at})
    code, message, shutdown_fault_at = stop_in_order(procs, sim, rec, code, message, interrupted)
    if shutdown_fault_at is not None:
        folder.write_json("supervision.json", {"noticed_at": shutdown_fault_at, "code": code, "phase": SHUTDOWN,
                                               "message": message})
    code, message = check_recording(rec, folder.bag_dir, code, message)
    return _result(procs, code, message, domain, time.monotonic() - t0, sim_log, folder)


def _start_processes(order: list[NodeSpec], groups, folder: RunFolder, env: dict, procs: list,
                     lease_fd: int) -> None:
    """Every process of the layout's `groups`, in order, appended to `procs` as it starts (a missing executable
    stops the launch there, with the processes already started in `procs`); each holds `lease_fd`."""
    specs = {spec.name: spec for spec in order}
    params = write_params_files(order, folder)
    for group in groups:
        name = process_layout.process_name(group, list(specs))
        if len(group) == 1:
            procs.append(_start(name, group, node_command(specs[name], params[name]), None, folder, env, lease_fd))
        else:
            manifest = folder.manifest(name)
            command = container_command([specs[n] for n in group], params, manifest)
            procs.append(_start(name, group, command, manifest, folder, env, lease_fd))


def _start(name: str, group: tuple, command: list[str], manifest: Path | None, folder: RunFolder,
           env: dict, lease_fd: int) -> RunProcess:
    """One process in a session of its own, its output in its log, dying with the launcher and holding the
    domain's lease (`lease_fd`); a container forks from a warm launcher (and inherits both)."""
    log, exit_file = folder.log(name), folder.exit_file(name)
    process_env = {**env, EXIT_CODE_FILE_VARIABLE: str(exit_file)}
    if manifest is not None and container_fork.available():
        popen = container_fork.start(manifest, log, process_env)
    else:
        with open(log, "wb") as out:
            popen = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, env=process_env,
                                     start_new_session=True, stdin=subprocess.DEVNULL, pass_fds=(lease_fd,),
                                     preexec_fn=arm_in_child(os.getpid()))
    return RunProcess(name, group, popen, log, exit_file=exit_file)


def _result(procs: list[RunProcess], code: int, message: str, domain: int, wall_s: float, sim_log: SimLog,
            folder: RunFolder) -> LaunchResult:
    """The run's account, also written to resources.json."""
    result = LaunchResult(code, domain, wall_s, {p.name: p.exit_code for p in procs}, message,
                          {p.name: p.peak_rss_kb for p in procs}, {p.name: p.cpu_s for p in procs},
                          sim_log.phase, sim_log.step, sim_log.steps)
    folder.write_json("resources.json", {"wall_s": result.wall_s, "peak_rss_kb": result.peak_rss_kb,
                                         "cpu_s": result.cpu_s, "exit_codes": result.node_exit_codes}, indent=2)
    return result
