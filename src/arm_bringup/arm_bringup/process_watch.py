"""How the launcher watches the processes of a run while the sim runs: their ends (pidfds), the run's phase, its
time-outs, and what an end means for the run (`watch_run`, `end_verdict`).

A process's end is an event: each process has a pidfd (Linux ≥ 5.3), readable once it has exited, so the
launcher's wait returns the moment one ends, in any phase. The phase comes from the simulator's own lines
in its log: `progress 0/N` when step 0 goes (start-up is over), `end of run: exit C` when it ends the run
(shutdown begins). A process that stops answering without exiting (SIGSTOP, a deadlock) has no event: the
time-outs below find it, and the processes the kernel reports stopped (state T) are named.

Time-outs, and why each is what it is:
- start-up: the sim gives up on a node that never announced itself after its `start_timeout_s` (its own
  message names the node); the launcher gives the sim that long plus `HANG_MARGIN_S`, so only a sim that is
  itself hung reaches the launcher's bound. The sim counts from when it is built, which on a loaded 2-core
  machine came up to about 20 s after its process started (measured), hence the margin.
- stepping: the sim prints a progress line every 0.5 s while it runs, even while it waits for a command; a
  silent controller is the driver's watchdog's (`watchdog_s`), a silent loop the sim's (`answer_timeout_s`).
  No progress line for `HEARTBEAT_TIMEOUT_S` means the sim itself is hung. A sim that has printed its end of
  run exits within about 3 s (its subscribers' acknowledgements): one still there after `STOP_TIMEOUT_S` is
  hung too.
- shutdown: every process gets `STOP_TIMEOUT_S` after the launcher's stop signal, then SIGKILL, and the
  process is named. The recorder is stopped once every other process has exited (each has waited for its
  subscribers to acknowledge what it sent): it does not wait to see them leave the DDS graph, whose news
  can come late or, for a node killed, only when its lease expires.
"""
from __future__ import annotations

import os
import re
import select
import signal
import time
from pathlib import Path

from arm_common.errors import EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERRUPTED, EXIT_NODE_FAILED, EXIT_RECORDING
from arm_sim.supervisor import END_OF_RUN

START_UP, STEPPING, SHUTDOWN = "start-up", "stepping", "shutdown"
HANG_MARGIN_S = 30.0
HEARTBEAT_TIMEOUT_S = 10.0
STOP_TIMEOUT_S = 10.0
_PROGRESS = re.compile(r"^progress (\d+)/(\d+)$")
_SIM_ENDING = re.compile(r"\[(?:INFO|ERROR)\] \[[\d.]+\] \[sim\]: (.*?); steps=")   # the sim's last log line


def indent(text: str) -> str:
    """Lines of a log quoted in a message, each after '  | '."""
    return "\n".join(f"  | {line}" for line in text.splitlines()) or "  | (empty)"


def describe_exit(returncode: int) -> str:
    """'exit code 1' or 'killed by SIGKILL' (Popen's negative return code is the signal)."""
    if returncode < 0:
        try:
            return f"killed by {signal.Signals(-returncode).name}"
        except ValueError:
            return f"killed by signal {-returncode}"
    return f"exit code {returncode}"


def process_state(pid: int) -> str:
    """The kernel's state letter of a process ('R', 'S', 'T' stopped, 'Z'...), '' once it is gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return ""


class SimLog:
    """The simulator's log read as it grows: the run's phase, the last step it announced, and since when the sim
    has been quiet as its phase counts it (`quiet_since`: the start, its last progress line, its end of run)."""

    def __init__(self, path: Path, now: float):
        self.path, self._offset, self._partial = path, 0, ""
        self.phase = START_UP
        self.step = self.steps = 0
        self.quiet_since = now
        self.reason = ""
        self.end_seen_at: float | None = None     # wall time the sim's end of run was read

    def read(self, now: float) -> str:
        """Read what the sim has written since the last call (`now` on the caller's clock); the phase."""
        try:
            with open(self.path, "rb") as f:
                f.seek(self._offset)
                chunk = f.read()
        except OSError:
            return self.phase
        self._offset += len(chunk)
        lines = (self._partial + chunk.decode(errors="replace")).split("\n")
        self._partial = lines.pop()   # a line still being written is read whole next time
        for line in lines:
            self._read_line(line, now)
        return self.phase

    def _read_line(self, line: str, now: float) -> None:
        if m := _PROGRESS.match(line.strip()):
            self.step, self.steps = int(m[1]), int(m[2])
            if self.phase != SHUTDOWN:
                self.phase, self.quiet_since = STEPPING, now
        elif line.startswith(END_OF_RUN):
            self.phase, self.end_seen_at, self.quiet_since = SHUTDOWN, time.time(), now
        elif m := _SIM_ENDING.search(line):
            self.reason = m[1]

    def end_reason(self) -> str:
        """Why the sim ended the run, as it logged it ('' before it did)."""
        return self.reason

    def where(self) -> str:
        """The phase as a user reads it: 'start-up (before step 0)', 'stepping (step 120 of 2000)', 'shutdown'."""
        if self.phase == START_UP:
            return "start-up (before step 0)"
        if self.phase == STEPPING:
            return f"stepping (near step {self.step} of {self.steps})"
        return "shutdown (after the last step)"


class ProcessWatch:
    """A pidfd per process: `wait(timeout)` returns the processes that have ended since the last call."""

    def __init__(self, procs):
        self._fds = {os.pidfd_open(p.popen.pid): p for p in procs}
        self._poll = select.poll()
        for fd in self._fds:
            self._poll.register(fd, select.POLLIN)

    def wait(self, timeout_s: float) -> list:
        ended = []
        for fd, _ in self._poll.poll(timeout_s * 1000):
            proc = self._fds.pop(fd)
            self._poll.unregister(fd)
            os.close(fd)
            proc.popen.wait()      # reap it: it has exited, this does not block
            ended.append(proc)
        return ended

    def close(self) -> None:
        for fd in self._fds:
            os.close(fd)
        self._fds.clear()


def is_stopped(pid: int) -> bool:
    """Whether the kernel reports the process stopped (SIGSTOP, or traced: state T or t)."""
    return process_state(pid) in ("T", "t")


def stopped_processes(procs) -> list[str]:
    """The processes the kernel reports stopped (SIGSTOP: state T), as a message names them."""
    return [f"{p.label} is stopped (process state T: SIGSTOP)" for p in procs
            if p.popen.returncode is None and is_stopped(p.popen.pid)]


def hang_message(sim_log: SimLog, now: float, start_timeout_s: float) -> str | None:
    """The launcher's own time-outs while the sim runs (see the module's docstring); None: nothing is late."""
    quiet = now - sim_log.quiet_since
    if sim_log.phase == START_UP and quiet > start_timeout_s + HANG_MARGIN_S:
        return (f"the sim did not start stepping within {start_timeout_s + HANG_MARGIN_S:.0f} s "
                f"(its start_timeout_s {start_timeout_s:g} s + {HANG_MARGIN_S:g} s): it stopped answering")
    if sim_log.phase == STEPPING and quiet > HEARTBEAT_TIMEOUT_S:
        return (f"the sim printed no progress for {HEARTBEAT_TIMEOUT_S:g} s near step {sim_log.step}: "
                "it stopped answering")
    if sim_log.phase == SHUTDOWN and quiet > STOP_TIMEOUT_S:
        return (f"the sim completed every step but did not exit within {STOP_TIMEOUT_S:g} s of its end of run: "
                "it stopped answering")
    return None


def end_verdict(p, sim, rec, sim_log: SimLog) -> tuple[int, str] | None:
    """What the end of process `p` while the sim runs means for the run: (exit code, message), or None for
    nothing (a recorder that shares its process with other nodes closes once the sim has reported the end)."""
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


def _first_end(ended: list, procs: list, sim, rec, sim_log: SimLog) -> tuple[int, str] | None:
    """The verdict of the first of the processes just ended that decides the run, or None."""
    for p in ended:
        verdict = end_verdict(p, sim, rec, sim_log)
        if verdict is not None:
            code, message = verdict
            if code == EXIT_NODE_FAILED:   # a node's end: name what is stopped too (a SIGSTOPped neighbour)
                message = "\n".join([message, *stopped_processes(procs)])
            return code, message
    return None


def watch_run(procs: list, sim, rec, interrupted: list, progress, start_timeout_s: float) -> tuple[int, str, SimLog]:
    """Wait until the sim's process ends, a process ends before it, a time-out finds a hung one, or a signal.

    Parameters
    ----------
    procs : list of arm_bringup.run_process.RunProcess
        Every process of the run; `sim` and `rec` are those of the sim and of the recorder (maybe one).
    interrupted : list
        The signals the launcher has received so far (filled by its handler).
    progress : callable or None
        Called with the sim's log file on every look (a progress bar).
    start_timeout_s : float
        The sim's own `start_timeout_s`, which bounds start-up (see `hang_message`).

    Returns
    -------
    (exit code, message, the sim's log as read)
        The message names the process, how it ended, the phase and the last lines of its log.
    """
    watch = ProcessWatch(procs)
    sim_log = SimLog(sim.log, time.monotonic())
    try:
        while True:
            ended = watch.wait(0.1)
            now = time.monotonic()
            sim_log.read(now)
            if interrupted:
                return EXIT_INTERRUPTED, f"interrupted by {signal.Signals(interrupted[0]).name}", sim_log
            if (verdict := _first_end(ended, procs, sim, rec, sim_log)) is not None:
                return (*verdict, sim_log)
            if (hung := hang_message(sim_log, now, start_timeout_s)) is not None:
                return EXIT_NODE_FAILED, "\n".join([hung, *stopped_processes(procs)]), sim_log
            for p in procs:
                p.sample_usage()
            if progress is not None:
                progress(sim.log)
    finally:
        watch.close()
