"""How the launcher watches the processes of a run: their ends (pidfds), the run's phase, and its time-outs.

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

from arm_sim.supervisor import END_OF_RUN

START_UP, STEPPING, SHUTDOWN = "start-up", "stepping", "shutdown"
HANG_MARGIN_S = 30.0
HEARTBEAT_TIMEOUT_S = 10.0
STOP_TIMEOUT_S = 10.0
_PROGRESS = re.compile(r"^progress (\d+)/(\d+)$")
_SIM_ENDING = re.compile(r"\[(?:INFO|ERROR)\] \[[\d.]+\] \[sim\]: (.*?); steps=")   # the sim's last log line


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
    """The simulator's log read as it grows: the run's phase, the last step it announced, when it last did."""

    def __init__(self, path: Path, now: float):
        self.path, self._offset, self._partial = path, 0, ""
        self.phase = START_UP
        self.step = self.steps = 0
        self.last_progress = now
        self.reason = ""
        self.end_seen_at: float | None = None     # wall time the sim's end of run was read
        self.ended_at = 0.0                        # the same on the `now` clock of `read`

    def read(self, now: float) -> str:
        try:
            with open(self.path, "rb") as f:
                f.seek(self._offset)
                chunk = f.read()
        except OSError:
            return self.phase
        self._offset += len(chunk)
        lines = (self._partial + chunk.decode(errors="replace")).split("\n")
        self._partial = lines.pop()
        for line in lines:
            if m := _PROGRESS.match(line.strip()):
                self.step, self.steps = int(m[1]), int(m[2])
                self.last_progress = now
                if self.phase == START_UP:
                    self.phase = STEPPING
            elif line.startswith(END_OF_RUN):
                self.phase, self.end_seen_at, self.ended_at = SHUTDOWN, time.time(), now
            elif m := _SIM_ENDING.search(line):
                self.reason = m[1]
        return self.phase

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


def hang_message(sim_log: SimLog, now: float, started_at: float, start_timeout_s: float) -> str | None:
    """The launcher's own time-outs while the sim runs (see the module's docstring); None: nothing is late."""
    if sim_log.phase == START_UP and now - started_at > start_timeout_s + HANG_MARGIN_S:
        return (f"the sim did not start stepping within {start_timeout_s + HANG_MARGIN_S:.0f} s "
                f"(its start_timeout_s {start_timeout_s:g} s + {HANG_MARGIN_S:g} s): it stopped answering")
    if sim_log.phase == STEPPING and now - sim_log.last_progress > HEARTBEAT_TIMEOUT_S:
        return (f"the sim printed no progress for {HEARTBEAT_TIMEOUT_S:g} s near step {sim_log.step}: "
                "it stopped answering")
    if sim_log.phase == SHUTDOWN and now - sim_log.ended_at > STOP_TIMEOUT_S:
        return (f"the sim completed every step but did not exit within {STOP_TIMEOUT_S:g} s of its end of run: "
                "it stopped answering")
    return None
