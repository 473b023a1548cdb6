"""Killing a launcher and finding what it left: the processes of a run by their ancestry and their environment,
never by name, and the time until the last of them is gone."""
import os
import signal
import time
from pathlib import Path

from arm_common.launcher_death import LAUNCHER_VARIABLE


def _stat(pid: int) -> list[str] | None:
    """/proc/<pid>/stat after the command's name: [state, ppid, ...]; None once the process is gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def alive(pid: int) -> bool:
    """Whether `pid` runs (a zombie has ended: only its parent's wait is left)."""
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z"


def descendants(root: int) -> set[int]:
    """Every live process under `root`, by ppid (its children, theirs, ...)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (fields := _stat(int(entry.name))) is not None and fields[0] != "Z":
            parents[int(entry.name)] = int(fields[1])
    found, frontier = set(), {root}
    while frontier:
        frontier = {pid for pid, ppid in parents.items() if ppid in frontier} - found
        found |= frontier
    return found


def named_by(launcher: int) -> set[int]:
    """Every live process whose environment (as it was exec'd) names `launcher` as its launcher."""
    mark = f"{LAUNCHER_VARIABLE}={launcher}".encode()
    found = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            environ = (entry / "environ").read_bytes()
        except OSError:
            continue
        if mark in environ.split(b"\0") and alive(int(entry.name)):
            found.add(int(entry.name))
    return found


def kill_launcher(launcher: int, sig: int) -> tuple[set[int], float]:
    """`sig` to `launcher` alone, held (SIGSTOP) meanwhile so that the set of its processes cannot change
    between the look and the signal: (its processes then, the monotonic time of the signal)."""
    os.kill(launcher, signal.SIGSTOP)
    try:
        run = descendants(launcher) | named_by(launcher)
        sent = time.monotonic()
        os.kill(launcher, sig)
    finally:
        if sig != signal.SIGKILL:
            os.kill(launcher, signal.SIGCONT)
    return run, sent


def wait_gone(pids: set[int], sent: float, limit_s: float) -> float:
    """Seconds from `sent` until the last of `pids` had ended, polled every 10 ms for up to `limit_s`; the
    caller compares it with its bound."""
    while any(alive(p) for p in pids) and time.monotonic() - sent < limit_s:
        time.sleep(0.01)
    return time.monotonic() - sent
