"""The project's launcher: every node of a run as its own OS process, the way `ros2 run` starts it.

Each run gets a free ROS_DOMAIN_ID (1–100: a lock file for our own runs plus a check that no DDS
participant holds the domain's port) and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. Each node gets a ROS 2
parameter file, its own process group and a log file under `<bag>/logs/`. The recorder starts first and
the simulator last; when the simulator ends, the other nodes get SIGINT, the recorder closes the bag once
their publishers are gone (or, when a node was killed, once every node has exited and its queue is
drained). SIGINT/SIGTERM to the launcher stop every node; a node that fails is named.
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
    spec: NodeSpec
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
    def name(self):
        return self.spec.name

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


def launch(nodes: list[NodeSpec], bag_dir: Path, run_info: dict, progress=None,
           domain: int | None = None, compose: bool = False, on_domain=None) -> LaunchResult:
    """Run the stack to completion. `progress(sim_log)` is called while the simulator runs.

    compose=True: the same nodes, parameter files and recording, in one `composed` process.
    on_domain(domain): called once the run's ROS_DOMAIN_ID is chosen, before any node starts.
    """
    bag_dir = Path(bag_dir)
    if bag_dir.exists():
        raise LaunchError(f"{bag_dir} exists already; choose another --out")
    work = bag_dir.parent / f".{bag_dir.name}.run"
    (work / "params").mkdir(parents=True, exist_ok=True)
    (work / "logs").mkdir(exist_ok=True)
    lease = DomainLease(domain, exact=domain is not None)
    if on_domain is not None:
        on_domain(lease.domain)
    run_info = {**run_info, "ros_domain_id": lease.domain}
    (work / "run_info.json").write_text(json.dumps(run_info, indent=2, default=str))
    recorder = NodeSpec("arm_recording", "recorder", "recorder",
                        {"bag": str(bag_dir), "run_info": str(work / "run_info.json")})
    order = [recorder] + nodes
    env = node_environment(lease.domain)
    procs: list[Proc] = []
    interrupted = []

    def on_signal(signum, frame):
        interrupted.append(signum)
    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    t0 = time.monotonic()
    def start(spec: NodeSpec, cmd: list[str]):
        log = work / "logs" / f"{spec.name}.log"
        with open(log, "wb") as out:
            popen = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env,
                                     start_new_session=True, stdin=subprocess.DEVNULL)
        procs.append(Proc(spec, popen, log))

    try:
        manifest = []
        for spec in order:
            params_file = work / "params" / f"{spec.name}.yaml"
            write_params_file(params_file, spec.name, spec.params)
            manifest.append({"package": spec.package, "executable": spec.executable, "name": spec.name,
                             "params": str(params_file)})
            if not compose:
                exe = find_executable(spec.package, spec.executable)
                start(spec, [str(exe), "--ros-args", "-r", f"__node:={spec.name}", "--params-file", str(params_file)])
        if compose:
            (work / "composed.json").write_text(json.dumps(manifest, indent=2))
            start(NodeSpec("arm_bringup", "composed", "composed", {}),
                  [str(find_executable("arm_bringup", "composed")), "--manifest", str(work / "composed.json")])
            (work / "pids.json").write_text(json.dumps({"composed": procs[0].popen.pid}))
            code, message = _supervise(procs, procs[0], interrupted, progress)
            return _result(procs, code, message, lease.domain, t0, work)
        (work / "pids.json").write_text(json.dumps({p.name: p.popen.pid for p in procs}))
        sim = procs[-1]
        code, message = _supervise(procs, sim, interrupted, progress)
        sim_ended = sim.popen.poll() is not None
        rec, nodes = procs[0], procs[1:]
        for p in nodes:
            p.stop()          # the sim too, when it did not end by itself
        if not sim_ended or any(p.popen.returncode < 0 for p in nodes):
            # The recorder waits for the sim's end of run and for the run's nodes to leave the DDS graph, where
            # a killed one stays until its lease expires (about 20 s). Every node has exited: only drain.
            rec.signal(signal.SIGINT)
        try:
            rec.popen.wait(RECORDER_TIMEOUT_S if not interrupted else STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            rec.stop()
        if rec.popen.returncode not in (0, EXIT_INTERRUPTED):
            # A killed recorder leaves no MCAP summary: make the bag complete again (kept: the original).
            from arm_recording.reindex import reindex
            lost = reindex(bag_dir) if (bag_dir / f"{bag_dir.name}_0.mcap").exists() else "no recording"
            code = code or 1
            message += f"\nrecorder failed (exit {rec.popen.returncode}); bag reindexed: {lost}"
        return _result(procs, code, message, lease.domain, t0, work)
    finally:
        for p in procs:
            p.stop(2.0)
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


def _supervise(procs: list[Proc], sim: Proc, interrupted: list, progress) -> tuple[int, str]:
    """Wait for the simulator. A node that rejects its parameters stops the launch; a node that dies
    mid-run is named, and the run is left to end by itself (the driver's watchdog and the simulator do that)
    for up to DEAD_NODE_GRACE_S before the launcher stops it."""
    dead: dict[str, tuple[int, float]] = {}
    while True:
        if interrupted:
            for p in reversed(procs[1:]):
                p.signal(signal.SIGINT)
            procs[0].signal(signal.SIGINT)
            return EXIT_INTERRUPTED, f"interrupted by signal {interrupted[0]}"
        for p in procs:
            rc = p.popen.poll()
            if rc is None or p is sim:
                continue
            if rc == EXIT_BAD_PARAMETER:
                return EXIT_BAD_PARAMETER, f"node '{p.name}' rejected its parameters:\n{p.tail(5)}"
            if sim.popen.poll() is None and p.name not in dead:
                dead[p.name] = (rc, time.monotonic())
        died = "".join(f"\nnode '{n}' exited with code {rc} before the run ended" for n, (rc, _) in dead.items())
        rc = sim.popen.poll()
        if rc is not None:
            if rc == 0 and not dead:
                return 0, "run complete"
            return rc or 1, f"sim exited with code {rc}:\n{sim.tail(3)}{died}"
        if dead and time.monotonic() - min(t for _, t in dead.values()) > DEAD_NODE_GRACE_S:
            return 1, f"the run did not end by itself{died}"
        for p in procs:
            p.sample_memory()
        if progress is not None:
            progress(sim.log)
        time.sleep(0.1)
