"""The project's launcher: the nodes of a run as OS processes, the way `ros2 run` starts them.

Each run gets a free ROS_DOMAIN_ID (1–100: a lock file for our own runs plus a check that no DDS
participant holds the domain's port) and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. Each node gets a ROS 2
parameter file. The `layout` (arm_bringup.layout) says which nodes share a process: a node alone runs its
own executable, several run in a `composed` container (arm_bringup.composed) that reads a manifest of them.
Each process has its own process group and a log file under `<bag>/logs/`, and is in pids.json and
resources.json. The recorder's process starts first and the simulator's last; when the simulator's process
ends, the other processes get SIGINT, and the recorder closes the bag once their publishers are gone (or,
when one was killed, once every other process has exited and its queue is drained). SIGINT/SIGTERM to the
launcher stop every process; a node or container that fails is named.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from arm_bringup import layout as process_layout
from arm_common.system import NodeSpec

DOMAIN_RANGE = range(1, 101)
LOCK_DIR = Path(os.environ.get("ARM_LOCK_DIR", "/tmp/arm_stack_domains"))
STOP_TIMEOUT_S = 10.0
RECORDER_TIMEOUT_S = 60.0
DEAD_NODE_GRACE_S = 30.0
EXIT_BAD_PARAMETER = 2
EXIT_INTERRUPTED = 130


class LaunchError(RuntimeError):
    def __init__(self, message: str, exit_code: int = 1):
        super().__init__(message)
        self.exit_code = exit_code


def _domain_port_free(domain: int) -> bool:
    """RTPS: participant 0 of a domain binds unicast port 7400 + 250·domain + 10 (PB + DG·d + d1)."""
    port = 7400 + 250 * domain + 10
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


class DomainLease:
    """Holds a ROS_DOMAIN_ID for the length of a run (flock on a file: released even if we are killed)."""

    def __init__(self, preferred: int | None = None, exact: bool = False):
        """exact: that domain or none (a user's explicit choice: other participants may be there on purpose)."""
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        if exact:
            handle = open(LOCK_DIR / f"{preferred}.lock", "w")
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                raise LaunchError(f"ROS_DOMAIN_ID {preferred} is in use by another run of ours")
            self.domain, self._handle = preferred, handle
            return
        order = list(DOMAIN_RANGE)
        start = (os.getpid() % len(order)) if preferred is None else order.index(preferred)
        for domain in order[start:] + order[:start]:
            handle = open(LOCK_DIR / f"{domain}.lock", "w")
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                continue
            if _domain_port_free(domain):
                self.domain, self._handle = domain, handle
                return
            handle.close()
        raise LaunchError("no free ROS_DOMAIN_ID in 1-100")

    def release(self):
        self._handle.close()


def find_executable(package: str, executable: str) -> Path:
    """<prefix>/lib/<package>/<executable> on AMENT_PREFIX_PATH, as `ros2 run` looks it up."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        candidate = Path(prefix) / "lib" / package / executable
        if prefix and candidate.is_file():
            return candidate
    raise LaunchError(f"executable {package}/{executable} not found on AMENT_PREFIX_PATH "
                      "(build the workspace: ./arm build)")


def write_params_file(path: Path, node: str, params: dict) -> None:
    """A ROS 2 parameter file (`node: ros__parameters: {...}`)."""
    def plain(v):
        return float(v) if isinstance(v, float) else v
    path.write_text(yaml.safe_dump({node: {"ros__parameters": {k: plain(v) for k, v in params.items()}}},
                                   sort_keys=True))


def process_cpu_s(pid: int) -> float:
    """CPU time (user + system, every thread) a live process has used so far [s]."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@dataclass
class Proc:
    """One OS process of a run: a node's executable, or a `composed` container of several nodes."""
    name: str
    nodes: tuple
    popen: subprocess.Popen
    log: Path
    peak_rss_kb: int = 0
    cpu_s: float = 0.0

    def sample_memory(self) -> None:
        """Peak resident memory (VmHWM) and CPU time (user + system) so far, read while the process lives."""
        try:
            for line in open(f"/proc/{self.popen.pid}/status"):
                if line.startswith("VmHWM:"):
                    self.peak_rss_kb = max(self.peak_rss_kb, int(line.split()[1]))
                    break
            self.cpu_s = max(self.cpu_s, process_cpu_s(self.popen.pid))
        except (OSError, IndexError, ValueError):
            pass

    @property
    def label(self) -> str:
        """How messages name it: the node, or the container and its nodes."""
        if len(self.nodes) == 1:
            return f"node '{self.name}'"
        return f"container '{self.name}' (nodes {', '.join(self.nodes)})"

    def signal(self, sig):
        if self.popen.poll() is None:
            try:
                os.killpg(self.popen.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, timeout: float = STOP_TIMEOUT_S) -> int:
        self.signal(signal.SIGINT)
        try:
            return self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.signal(signal.SIGKILL)
            return self.popen.wait()

    @staticmethod
    def stop_all(procs: list["Proc"], timeout: float = STOP_TIMEOUT_S) -> None:
        """SIGINT every one at once, then SIGKILL those still running after `timeout`."""
        for p in procs:
            p.signal(signal.SIGINT)
        deadline = time.monotonic() + timeout
        for p in procs:
            try:
                p.popen.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.signal(signal.SIGKILL)
                p.popen.wait()

    def tail(self, n: int = 15) -> str:
        try:
            return "\n".join(self.log.read_text(errors="replace").splitlines()[-n:])
        except OSError:
            return ""


@dataclass
class LaunchResult:
    exit_code: int
    domain: int
    wall_s: float
    node_exit_codes: dict = field(default_factory=dict)
    message: str = ""
    peak_rss_kb: dict = field(default_factory=dict)
    cpu_s: dict = field(default_factory=dict)


def node_environment(domain: int) -> dict:
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    return env


def layout_setting(settings: dict) -> str:
    """The run's `layout` (or its alias `compose`) from its settings; LaunchError (exit 2) when invalid."""
    try:
        return process_layout.layout_setting(settings)
    except process_layout.LayoutError as err:
        raise LaunchError(str(err), EXIT_BAD_PARAMETER) from err


def recorder_spec(bag_dir: Path, run_info_file: Path) -> NodeSpec:
    """The recorder of a run: a node like the others, started first."""
    return NodeSpec("arm_recording", "recorder", "recorder", {"bag": str(bag_dir), "run_info": str(run_info_file)})


def manifest_entry(spec: NodeSpec, params_file: Path) -> dict:
    """One node of a container's manifest (arm_bringup.composed)."""
    return {"package": spec.package, "executable": spec.executable, "name": spec.name, "params": str(params_file)}


def launch(nodes: list[NodeSpec], bag_dir: Path, run_info: dict, progress=None,
           domain: int | None = None, layout: str = "distributed", on_domain=None) -> LaunchResult:
    """Run the stack to completion. `progress(sim_log)` is called while the simulator runs.

    layout: which nodes share a process (arm_bringup.layout; checked before anything starts): a process
    per node, or containers (`composed` processes) of several nodes, with the same parameter files, topics and
    recording. on_domain(domain): called once the run's ROS_DOMAIN_ID is chosen, before any node starts.
    """
    bag_dir = Path(bag_dir)
    if bag_dir.exists():
        raise LaunchError(f"{bag_dir} exists already; choose another --out")
    work = bag_dir.parent / f".{bag_dir.name}.run"
    order = [recorder_spec(bag_dir, work / "run_info.json")] + nodes
    try:
        groups = process_layout.plan(layout, [(n.name, n.package) for n in order])
    except process_layout.LayoutError as err:
        raise LaunchError(str(err), EXIT_BAD_PARAMETER) from err
    (work / "params").mkdir(parents=True, exist_ok=True)
    (work / "logs").mkdir(exist_ok=True)
    lease = DomainLease(domain, exact=domain is not None)
    if on_domain is not None:
        on_domain(lease.domain)
    run_info = {**run_info, "ros_domain_id": lease.domain, "layout": layout}
    (work / "run_info.json").write_text(json.dumps(run_info, indent=2, default=str))
    env = node_environment(lease.domain)
    procs: list[Proc] = []
    interrupted = []

    def on_signal(signum, frame):
        interrupted.append(signum)
    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    t0 = time.monotonic()

    def start(name: str, group: tuple, cmd: list[str]) -> None:
        log = work / "logs" / f"{name}.log"
        with open(log, "wb") as out:
            popen = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env,
                                     start_new_session=True, stdin=subprocess.DEVNULL)
        procs.append(Proc(name, group, popen, log))

    try:
        specs = {spec.name: spec for spec in order}
        params = {}
        for spec in order:
            params[spec.name] = work / "params" / f"{spec.name}.yaml"
            write_params_file(params[spec.name], spec.name, spec.params)
        for group in groups:
            name = process_layout.process_name(group, list(specs))
            if len(group) == 1:
                spec = specs[name]
                cmd = [str(find_executable(spec.package, spec.executable)), "--ros-args", "-r",
                       f"__node:={spec.name}", "--params-file", str(params[name])]
            else:
                for n in group:   # as a lone node would be looked up: a missing one stops the launch here
                    find_executable(specs[n].package, specs[n].executable)
                manifest = work / "manifests" / f"{name}.json"
                manifest.parent.mkdir(exist_ok=True)
                manifest.write_text(json.dumps([manifest_entry(specs[n], params[n]) for n in group], indent=2))
                cmd = [str(find_executable("arm_bringup", "composed")), "--manifest", str(manifest)]
            start(name, group, cmd)
        (work / "pids.json").write_text(json.dumps({p.name: p.popen.pid for p in procs}))
        sim = next(p for p in procs if order[-1].name in p.nodes)
        rec = next(p for p in procs if order[0].name in p.nodes)
        code, message = _supervise(procs, sim, rec, interrupted, progress)
        sim_ended = sim.popen.poll() is not None
        others = [p for p in procs if p is not rec]
        Proc.stop_all(others)     # the sim too, when it did not end by itself
        if not sim_ended or any(p.popen.returncode < 0 for p in others):
            # The recorder waits for the sim's end of run and for the run's nodes to leave the DDS graph, where
            # a killed one stays until its lease expires (about 20 s). Every node has exited: only drain.
            rec.signal(signal.SIGINT)
        try:
            rec.popen.wait(RECORDER_TIMEOUT_S if not interrupted else STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            rec.stop()
        # A killed recorder leaves no MCAP summary: make the bag complete again (kept: the original). Whether it
        # did is the file's to say: a recorder that shares the sim's process exits with the sim's code.
        from arm_recording.reindex import reindex
        mcap = bag_dir / f"{bag_dir.name}_0.mcap"
        lost, reindexed = reindex(bag_dir) if mcap.exists() else ("no recording", None)
        rc = rec.popen.returncode
        if reindexed is not None or rc < 0 or (len(rec.nodes) == 1 and rc not in (0, EXIT_INTERRUPTED)):
            code = code or 1
            who = "recorder" if rec.name == "recorder" else f"recorder (in {rec.label})"
            message += f"\n{who} failed (exit {rc})" + (f"; bag reindexed: {lost}" if lost else "")
        return _result(procs, code, message, lease.domain, t0, work)
    finally:
        Proc.stop_all(procs, 2.0)
        for s, h in old.items():
            signal.signal(s, h)
        lease.release()
        if bag_dir.exists():
            shutil.move(str(work), str(bag_dir / "run"))


def _result(procs: list[Proc], code: int, message: str, domain: int, t0: float, work: Path) -> LaunchResult:
    result = LaunchResult(code, domain, time.monotonic() - t0, {p.name: p.popen.returncode for p in procs},
                          message, {p.name: p.peak_rss_kb for p in procs}, {p.name: p.cpu_s for p in procs})
    (work / "resources.json").write_text(json.dumps({"wall_s": result.wall_s, "peak_rss_kb": result.peak_rss_kb,
                                                     "cpu_s": result.cpu_s, "exit_codes": result.node_exit_codes},
                                                    indent=2))
    return result


def _supervise(procs: list[Proc], sim: Proc, rec: Proc, interrupted: list, progress) -> tuple[int, str]:
    """Wait for the simulator's process. A process that rejects its parameters stops the launch; one that
    dies mid-run is named, and the run is left to end by itself (the driver's watchdog and the simulator do
    that) for up to DEAD_NODE_GRACE_S before the launcher stops it."""
    dead: dict[str, tuple[int, float]] = {}
    while True:
        if interrupted:
            for p in reversed(procs):
                if p is not rec:
                    p.signal(signal.SIGINT)
            rec.signal(signal.SIGINT)
            return EXIT_INTERRUPTED, f"interrupted by signal {interrupted[0]}"
        for p in procs:
            rc = p.popen.poll()
            if rc is None or p is sim:
                continue
            if rc == EXIT_BAD_PARAMETER:
                return EXIT_BAD_PARAMETER, f"{p.label} rejected its parameters:\n{p.tail(5)}"
            if p is rec and rc == 0:
                continue      # a recorder beside other nodes closes the bag once the sim has reported the end
            if sim.popen.poll() is None and p.label not in dead:
                dead[p.label] = (rc, time.monotonic())
        died = "".join(f"\n{n} exited with code {rc} before the run ended" for n, (rc, _) in dead.items())
        rc = sim.popen.poll()
        if rc is not None:
            if rc == 0 and not dead:
                return 0, "run complete"
            if rc == EXIT_BAD_PARAMETER:
                return rc, f"{sim.label} rejected its parameters:\n{sim.tail(5)}"
            who = "sim" if len(sim.nodes) == 1 else f"sim (in {sim.label})"
            return rc or 1, f"{who} exited with code {rc}:\n{sim.tail(3)}{died}"
        if dead and time.monotonic() - min(t for _, t in dead.values()) > DEAD_NODE_GRACE_S:
            return 1, f"the run did not end by itself{died}"
        for p in procs:
            p.sample_memory()
        if progress is not None:
            progress(sim.log)
        time.sleep(0.1)
