"""One OS process of a run as the launcher keeps it: its nodes, its log, how it ended, what it used."""
from __future__ import annotations

import os
import signal
import subprocess
from dataclasses import dataclass
from pathlib import Path

from arm_common.errors import EXIT_INTERRUPTED


def process_cpu_s(pid: int) -> float:
    """CPU time (user + system, every thread) a live process has used so far [s]."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def peak_rss_kb(pid: int) -> int:
    """The peak resident memory (VmHWM) of a live process [kB]; 0 for one that has none (a zombie)."""
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    return 0


@dataclass
class RunProcess:
    """A node's executable, or a `composed` container of several nodes (`nodes`, in start order)."""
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

    @property
    def label(self) -> str:
        """How messages name it: the node, or the container and its nodes."""
        if len(self.nodes) == 1:
            return f"node '{self.name}'"
        return f"container '{self.name}' (nodes {', '.join(self.nodes)})"

    def stopped_as_asked(self) -> bool:
        """Whether it ended as the launcher's stop signal makes a process end: 0, 130, or SIGTERM before rclpy
        handled it."""
        return self.asked_to_stop and self.exit_code in (0, EXIT_INTERRUPTED, -signal.SIGTERM)

    def sample_usage(self) -> None:
        """Peak resident memory and CPU time so far, read while the process lives (nothing once it is gone)."""
        try:
            self.peak_rss_kb = max(self.peak_rss_kb, peak_rss_kb(self.popen.pid))
            self.cpu_s = max(self.cpu_s, process_cpu_s(self.popen.pid))
        except (OSError, IndexError, ValueError):
            pass

    def signal(self, sig: int) -> None:
        """`sig` to its process group, while it runs."""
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

    def kill(self) -> None:
        """SIGKILL to its process group, and reap it."""
        self.signal(signal.SIGKILL)
        self.popen.wait()

    def tail(self, n: int = 15) -> str:
        """The last `n` lines of its log ('' without one)."""
        try:
            return "\n".join(self.log.read_text(errors="replace").splitlines()[-n:])
        except OSError:
            return ""


def kill_all(procs: list[RunProcess]) -> None:
    """Kill every process that still runs, and reap it."""
    for p in procs:
        if p.popen.poll() is None:
            p.kill()
