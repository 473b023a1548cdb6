"""The project's launcher: the nodes of a run as OS processes, the way `ros2 run` starts them.

Each run gets a free ROS_DOMAIN_ID (1–100: a lock file for our own runs plus a check that no DDS
participant holds the domain's port) and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. Each node gets a ROS 2
parameter file. The `layout` (arm_bringup.layout) says which nodes share a process: a node alone runs its
own executable, several run in a `composed` container (arm_bringup.composed) that reads a manifest of them.
Each process has its own process group and a log file under `<bag>/logs/`, and is in pids.json and
resources.json. The recorder's process starts first and the simulator's last.

Supervision (arm_bringup.supervision): the end of any process wakes the launcher at once (a pidfd each). A
process that ends before the run does, in start-up, stepping or shutdown, ends the run (exit 4; 5 for the
recorder), named with how it ended, the phase and the last lines of its log; a hung one is found by the
time-outs of its phase. Then, and when the run ends well, the rest is stopped in order: the sim, the other
nodes, and the recorder last, which drains its queue and closes the bag (after a good run its bag must
hold the sim's final status, else exit 5). SIGINT/SIGTERM to the launcher stop the run the same way (exit
130); a second one kills every process at once.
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

from arm_bringup import container_fork
from arm_bringup import layout as process_layout
from arm_bringup.supervision import (SHUTDOWN, STOP_TIMEOUT_S, ProcessWatch, SimLog,
                                     describe_exit, hang_message, is_stopped, stopped_processes)
from arm_common.errors import (EXIT_BAD_INPUT, EXIT_CODE_FILE_VARIABLE, EXIT_DIVERGED, EXIT_INTERRUPTED,
                                EXIT_NODE_FAILED, EXIT_RECORDING, STACKS_SIGNAL, ArmError, announced_exit_code)
from arm_common.system import NodeSpec

DOMAIN_RANGE = range(1, 101)
LOCK_DIR = Path(os.environ.get("ARM_LOCK_DIR", "/tmp/arm_stack_domains"))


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
    asked_to_stop: bool = False     # the launcher sent its stop signal (an end after it is not a fault)
    exit_file: Path | None = None   # where the process writes its exit code before it releases the middleware
    announced: int | None = None    # the code it wrote before it hung releasing the middleware (then killed)

    @property
    def exit_code(self) -> int | None:
        """The process's exit code; for one killed in the middleware's release, the code it announced."""
        return self.announced if self.announced is not None else self.popen.returncode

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

    def ask_to_stop(self) -> None:
        """SIGTERM to its process group: a node closes as on SIGINT, and one still importing Python ends
        without a KeyboardInterrupt traceback in its log."""
        self.asked_to_stop = True
        self.signal(signal.SIGTERM)

    @staticmethod
    def kill_all(procs: list["Proc"]) -> None:
        for p in procs:
            if p.popen.poll() is None:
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
    phase: str = ""          # where the run was when it ended (arm_bringup.supervision)
    step: int = 0            # the last step the sim announced, of `steps`
    steps: int = 0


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
        raise LaunchError(str(err), EXIT_BAD_INPUT) from err


def recorder_spec(bag_dir: Path, run_info_file: Path) -> NodeSpec:
    """The recorder of a run: a node like the others, started first."""
    return NodeSpec("arm_recording", "recorder", "recorder", {"bag": str(bag_dir), "run_info": str(run_info_file)})


def manifest_entry(spec: NodeSpec, params_file: Path) -> dict:
    """One node of a container's manifest (arm_bringup.composed)."""
    return {"package": spec.package, "executable": spec.executable, "name": spec.name, "params": str(params_file)}


class OutClaim:
    """A run's hold on its bag directory for the length of the run (flock on `.<bag>.lock` beside it, released
    even if the launcher is killed): a second run with the same --out is refused (exit 2) before it touches
    anything, also while the first has not created the bag yet."""

    def __init__(self, bag_dir: Path):
        self.path = bag_dir.parent / f".{bag_dir.name}.lock"
        bag_dir.parent.mkdir(parents=True, exist_ok=True)
        self._handle = open(self.path, "a")
        try:
            fcntl.flock(self._handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._handle.close()
            raise LaunchError(f"{bag_dir} is being written by another arm run: choose another --out",
                              EXIT_BAD_INPUT) from None
        if bag_dir.exists():
            self._handle.close()
            raise LaunchError(f"{bag_dir} exists already: choose another --out", EXIT_BAD_INPUT)

    def release(self) -> None:
        try:   # the lock file goes with the run, unless another run's file has replaced it meanwhile
            if os.stat(self.path).st_ino == os.fstat(self._handle.fileno()).st_ino:
                self.path.unlink()
        except OSError:
            pass
        self._handle.close()


def launch(nodes: list[NodeSpec], bag_dir: Path, run_info: dict, progress=None,
           domain: int | None = None, layout: str = "distributed", on_domain=None) -> LaunchResult:
    """Run the stack to completion. `progress(sim_log)` is called while the simulator runs.

    layout: which nodes share a process (arm_bringup.layout; checked before anything starts): a process
    per node, or containers (`composed` processes) of several nodes, with the same parameter files, topics and
    recording. on_domain(domain): called once the run's ROS_DOMAIN_ID is chosen, before any node starts.
    """
    claim = OutClaim(Path(bag_dir))
    try:
        return _launch_claimed(nodes, Path(bag_dir), run_info, progress, domain, layout, on_domain)
    finally:
        claim.release()


def _launch_claimed(nodes, bag_dir: Path, run_info: dict, progress, domain, layout, on_domain) -> LaunchResult:
    work = bag_dir.parent / f".{bag_dir.name}.run"
    order = [recorder_spec(bag_dir, work / "run_info.json")] + nodes
    try:
        groups = process_layout.plan(layout, [(n.name, n.package) for n in order])
    except process_layout.LayoutError as err:
        raise LaunchError(str(err), EXIT_BAD_INPUT) from err
    (work / "params").mkdir(parents=True, exist_ok=True)
    (work / "logs").mkdir(exist_ok=True)
    (work / "exit_codes").mkdir(exist_ok=True)   # each process's, written before its middleware's release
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

    def start(name: str, group: tuple, cmd: list[str], manifest: Path | None = None) -> None:
        log, exit_file = work / "logs" / f"{name}.log", work / "exit_codes" / name
        process_env = {**env, EXIT_CODE_FILE_VARIABLE: str(exit_file)}
        if manifest is not None and container_fork.available():
            popen = container_fork.start(manifest, log, process_env)
        else:
            with open(log, "wb") as out:
                popen = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=process_env,
                                         start_new_session=True, stdin=subprocess.DEVNULL)
        procs.append(Proc(name, group, popen, log, exit_file=exit_file))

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
                manifest = None
            else:
                for n in group:   # as a lone node would be looked up: a missing one stops the launch here
                    find_executable(specs[n].package, specs[n].executable)
                manifest = work / "manifests" / f"{name}.json"
                manifest.parent.mkdir(exist_ok=True)
                manifest.write_text(json.dumps([manifest_entry(specs[n], params[n]) for n in group], indent=2))
                cmd = [str(find_executable("arm_bringup", "composed")), "--manifest", str(manifest)]
            start(name, group, cmd, manifest)
        (work / "pids.json").write_text(json.dumps({p.name: p.popen.pid for p in procs}))
        sim = next(p for p in procs if order[-1].name in p.nodes)
        rec = next(p for p in procs if order[0].name in p.nodes)
        sim_params = order[-1].params
        code, message, sim_log = _supervise(procs, sim, rec, interrupted, progress,
                                            float(sim_params.get("start_timeout_s", 60.0)))
        # When the launcher knew how the run ends (benchmarks/fault_matrix.py reads the detection time from it).
        (work / "supervision.json").write_text(json.dumps({"noticed_at": time.time(), "code": code,
                                                           "phase": sim_log.phase, "message": message,
                                                           "sim_end_read_at": sim_log.end_seen_at}))
        code, message, shutdown_fault_at = _stop_in_order(procs, sim, rec, code, message, interrupted)
        if shutdown_fault_at is not None:
            (work / "supervision.json").write_text(json.dumps({"noticed_at": shutdown_fault_at, "code": code,
                                                               "phase": SHUTDOWN, "message": message}))
        # A killed recorder leaves no MCAP summary: make the bag complete again (kept: the original). Whether it
        # did is the file's to say: a recorder that shares the sim's process exits with the sim's code.
        from arm_recording.reindex import reindex
        mcap = bag_dir / f"{bag_dir.name}_0.mcap"
        try:
            lost, reindexed = reindex(bag_dir) if mcap.exists() else ("no recording", None)
        except ArmError as err:   # no room to reindex (a full disk): the bag stays as the recorder left it
            lost, reindexed = "", None
            message += f"\n{err}"
        rc = rec.exit_code
        who = "recorder" if rec.name == "recorder" else f"recorder (in {rec.label})"
        if rec.asked_to_stop and rc in (0, EXIT_INTERRUPTED, -signal.SIGTERM):
            if reindexed is not None:   # stopped while still starting, before it could close the bag
                message += f"\n{who} stopped before it closed the bag; bag reindexed: {lost}"
        elif reindexed is not None or (len(rec.nodes) == 1 and rc not in (0, EXIT_INTERRUPTED)):
            code = code or EXIT_RECORDING
            message += f"\n{who} failed ({describe_exit(rc)})" + (f"; bag reindexed: {lost}" if lost else "")
        result = _result(procs, code, message, lease.domain, t0, work)
        result.phase, result.step, result.steps = sim_log.phase, sim_log.step, sim_log.steps
        return result
    finally:
        Proc.kill_all(procs)
        for s, h in old.items():
            signal.signal(s, h)
        lease.release()
        if bag_dir.exists():
            shutil.move(str(work), str(bag_dir / "run"))


def _result(procs: list[Proc], code: int, message: str, domain: int, t0: float, work: Path) -> LaunchResult:
    result = LaunchResult(code, domain, time.monotonic() - t0, {p.name: p.exit_code for p in procs},
                          message, {p.name: p.peak_rss_kb for p in procs}, {p.name: p.cpu_s for p in procs})
    (work / "resources.json").write_text(json.dumps({"wall_s": result.wall_s, "peak_rss_kb": result.peak_rss_kb,
                                                     "cpu_s": result.cpu_s, "exit_codes": result.node_exit_codes},
                                                    indent=2))
    return result


def _supervise(procs: list[Proc], sim: Proc, rec: Proc, interrupted: list, progress,
               start_timeout_s: float) -> tuple[int, str, SimLog]:
    """Wait until the sim's process ends, a process ends before it, a time-out finds a hung one, or a signal.

    Every process's end wakes the wait at once (a pidfd each: arm_bringup.supervision). The message names
    the process, how it ended, the phase and the last lines of its log."""
    watch = ProcessWatch(procs)
    started_at = time.monotonic()
    sim_log = SimLog(sim.log, started_at)
    try:
        while True:
            ended = watch.wait(0.1)
            now = time.monotonic()
            sim_log.read(now)
            if interrupted:
                return EXIT_INTERRUPTED, f"interrupted by {signal.Signals(interrupted[0]).name}", sim_log
            for p in ended:
                verdict = _ended(p, sim, rec, sim_log)
                if verdict is not None:
                    code, message = verdict
                    if code == EXIT_NODE_FAILED:   # the sim's time-out or a node's end: name what is stopped
                        message = "\n".join([message, *stopped_processes(procs)])
                    return code, message, sim_log
            if (hung := hang_message(sim_log, now, started_at, start_timeout_s)) is not None:
                return EXIT_NODE_FAILED, "\n".join([hung, *stopped_processes(procs)]), sim_log
            for p in procs:
                p.sample_memory()
            if progress is not None:
                progress(sim.log)
    finally:
        watch.close()


def _ended(p: Proc, sim: Proc, rec: Proc, sim_log: SimLog) -> tuple[int, str] | None:
    """What the end of process `p` while the sim runs means for the run; None: nothing (a recorder that shares
    its process with other nodes closes once the sim has reported the end)."""
    rc = p.popen.returncode
    if rc == EXIT_BAD_INPUT:
        return EXIT_BAD_INPUT, f"{p.label} rejected its parameters:\n{p.tail(5)}"
    if p is sim and rc == 0:
        return 0, "run complete"
    if p is sim and rc in (EXIT_DIVERGED, EXIT_NODE_FAILED):   # the sim's own verdict, with its reason
        who = "sim" if len(sim.nodes) == 1 else f"sim (in {sim.label})"
        reason = sim_log.end_reason() or f"the last lines of its log {sim.log}:\n{indent(sim.tail(5))}"
        return rc, f"{who} ended the run with exit code {rc}: {reason}"
    if p is rec and rc == 0 and sim_log.phase == SHUTDOWN:
        return None
    code = EXIT_RECORDING if p is rec else EXIT_NODE_FAILED
    return code, (f"{p.label} ended during {sim_log.where()}: {describe_exit(rc)}; the last lines of its log "
                  f"{p.log}:\n{indent(p.tail(5))}")


STACKS_WAIT_S = 0.5   # for a process that did not stop to write its stacks before it is killed


def _failed_in_shutdown(p: Proc, rec: Proc) -> bool:
    """Whether a process ended badly after the sim's end: by itself (only the recorder may, with 0), or
    otherwise than as the launcher's stop signal makes it (0, 130, or SIGTERM before rclpy handles it)."""
    rc = p.exit_code
    if rc is None or (p.asked_to_stop and rc in (0, EXIT_INTERRUPTED, -signal.SIGTERM)):
        return False
    return not (p is rec and rc == 0)


def indent(text: str) -> str:
    return "\n".join(f"  | {line}" for line in text.splitlines()) or "  | (empty)"


def _stop_in_order(procs: list[Proc], sim: Proc, rec: Proc, code: int, message: str,
                   interrupted: list) -> tuple[int, str, float | None]:
    """Stop what still runs: the sim first (the loop), then the other nodes, the recorder last (it drains its
    queue and closes the bag). A process that does not stop within its time-out is killed and named; after a
    run the sim completed, one that ends badly is named as it ends (pidfds: at once). A second SIGINT/SIGTERM
    while stopping kills every process at once (the bag is then reindexed). Returns (code, message, the
    wall time the first fault of the shutdown was known, or None)."""
    faults: list[str] = []
    notes: list[str] = []   # said, not faults: a release of the middleware that hung after the work was done
    noticed: list[float] = []
    faulty: list[Proc] = []
    watch = ProcessWatch([p for p in procs if p.popen.poll() is None])
    shutdown_faults = code == 0 and not interrupted

    def fault(p: Proc, text: str) -> None:
        faults.append(text)
        noticed.append(time.time())
        faulty.append(p)

    def failed_now(p: Proc) -> None:
        if shutdown_faults and p is not sim and _failed_in_shutdown(p, rec):
            how = "by itself" if not p.asked_to_stop else "while it stopped"
            fault(p, f"{p.label} ended {how} during shutdown (after the last step): "
                     f"{describe_exit(p.popen.returncode)}; the last lines of its log {p.log}:\n{indent(p.tail(5))}")

    def wait(group: list[Proc], timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while (any(p.popen.returncode is None for p in group) and time.monotonic() < deadline
               and len(interrupted) < 2):
            for p in watch.wait(min(0.1, max(0.0, deadline - time.monotonic()))):
                failed_now(p)

    def stop(group: list[Proc], timeout_s: float = STOP_TIMEOUT_S) -> None:
        for p in group:
            p.ask_to_stop()
        wait(group, timeout_s)
        for p in group:
            if p.popen.returncode is None:
                if len(interrupted) < 2:
                    if is_stopped(p.popen.pid):
                        state = " (process state T: SIGSTOP)"
                    else:
                        p.signal(STACKS_SIGNAL)   # where it hangs, into its log
                        time.sleep(STACKS_WAIT_S)
                        state = f" (its threads' stacks are at the end of its log {p.log})"
                    p.announced = announced_exit_code(p.exit_file)
                    if p.announced is not None:
                        # Its work was done (the bag, the nodes closed): only the middleware's release hung.
                        notes.append(f"{p.label} hung releasing the middleware after its work was done (exit "
                                     f"code {p.exit_code}){state}: killed after {timeout_s:g} s")
                    else:
                        fault(p, f"{p.label} did not stop within {timeout_s:g} s of the stop signal{state}: "
                                 "killed")
                p.signal(signal.SIGKILL)
                p.popen.wait()

    try:
        for p in procs:      # those that ended between the supervision's last look and now
            if p.popen.returncode is not None and p is not sim:
                failed_now(p)
        others = [p for p in procs if p is not rec and p is not sim]
        if sim is not rec:
            stop([sim])
        stop(others)
        if rec.popen.returncode is None:
            # Every publisher has exited, its subscribers' acknowledgements awaited: nothing more can come.
            # The recorder drains its queue and closes the bag (it need not see them leave the DDS graph).
            stop([rec])
            if shutdown_faults and rec.exit_code == EXIT_INTERRUPTED:
                fault(rec, f"{rec.label} never recorded the sim's final status: the bag lacks the run's summary "
                           f"(its log {rec.log})")
        for p in watch.wait(0.0):   # ended, and reaped by a signal's poll() before the watch reported them
            failed_now(p)
    finally:
        watch.close()
    if len(interrupted) >= 2:
        return EXIT_INTERRUPTED, message + "\na second signal: every process was killed at once", None
    if faults:
        if code == 0:   # only the recorder failed: a recording fault (5), else a node failed (4)
            code = EXIT_RECORDING if all(p is rec for p in faulty) else EXIT_NODE_FAILED
            message = "the sim completed every step; then"
        message += "\n" + "\n".join(faults)
    message += "".join(f"\n{note}" for note in notes)
    return code, message, min(noticed) if noticed else None
