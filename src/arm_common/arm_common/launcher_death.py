"""A process of a run ends when the launcher that started it dies, however it dies (SIGKILL, the out-of-memory
killer, a closed terminal, a sweep's worker killed under it).

The launcher names itself in the environment of every process it starts (`ARM_LAUNCHER_PID`). Two things tie a
process to it, both armed by `die_with_launcher`:
- the kernel's parent-death signal (Linux's PR_SET_PDEATHSIG): SIGTERM, every node's clean stop (the recorder
  writes what it has and closes its bag), as soon as the launcher is gone. The launcher arms it already between
  the fork and the exec (`arm_in_child`), so that a process still importing Python goes too;
- a watch of the launcher's pidfd: `GRACE_S` after the launcher's death a process that is still there (hung in
  its clean stop, with nobody left to kill it) ends itself, so that every process is gone within
  GRACE_S plus the time the kernel takes to reap it.

A launcher that died between the fork and the arming left the process to another parent (init, a subreaper):
`die_with_launcher` then says so and the process stops at once. A process started by hand (`ros2 run`,
`ros2 launch`) names no launcher: nothing here applies to it (arm_common.run_end).
"""
from __future__ import annotations

import ctypes
import os
import select
import signal
import threading

from arm_common.errors import EXIT_INTERRUPTED

LAUNCHER_VARIABLE = "ARM_LAUNCHER_PID"
STOP_SIGNAL = signal.SIGTERM
PR_SET_PDEATHSIG = 1
# The clean stop of every node (its subscribers' acknowledgements: 3 s at most) fits in it; the recorder's close
# takes well under a second once the others have gone quiet.
GRACE_S = 4.0


def launcher_environment(environ: dict, pid: int | None = None) -> dict:
    """`environ` for a process this one (or `pid`) starts as its launcher."""
    return {**environ, LAUNCHER_VARIABLE: str(os.getpid() if pid is None else pid)}


def launcher_pid(environ) -> int | None:
    """The pid of the launcher named in `environ`; None when none is (a process started by hand)."""
    value = environ.get(LAUNCHER_VARIABLE)
    return int(value) if value and value.isdigit() and int(value) > 1 else None


def _libc_prctl():
    """libc's prctl, or None where there is none (not Linux)."""
    try:
        return ctypes.CDLL(None).prctl
    except (OSError, AttributeError):
        return None


_prctl = _libc_prctl()


def arm_parent_death(signum: int = STOP_SIGNAL, prctl=None) -> bool:
    """Ask the kernel for `signum` when this process's parent dies; False where that cannot be asked."""
    prctl = _prctl if prctl is None else prctl
    return prctl is not None and prctl(PR_SET_PDEATHSIG, int(signum)) == 0


def arm_in_child(launcher: int):
    """A Popen `preexec_fn` for a child of `launcher`: the parent-death signal, armed before the exec (it
    survives it); a launcher already gone by then ends the child there, before it runs anything."""
    def preexec() -> None:
        arm_parent_death()
        if os.getppid() != launcher:
            os.kill(os.getpid(), signal.SIGKILL)
    return preexec


def end_after_grace(pidfd: int, grace_s: float = GRACE_S, end=os._exit) -> None:
    """Block until the process of `pidfd` has ended, then `grace_s` later `end(EXIT_INTERRUPTED)`: this
    process's clean stop had that long."""
    select.select([pidfd], [], [])
    threading.Event().wait(grace_s)
    end(EXIT_INTERRUPTED)


def die_with_launcher(environ=os.environ, grace_s: float = GRACE_S) -> bool:
    """Tie this process to the launcher named in `environ` (module docstring). True when that launcher is
    already gone: the caller stops at once, nobody is left to stop it. False for a process started by hand."""
    launcher = launcher_pid(environ)
    if launcher is None:
        return False
    arm_parent_death()
    try:
        pidfd = os.pidfd_open(launcher)
    except ProcessLookupError:
        return True
    except OSError:   # a kernel without pidfds: the parent-death signal alone
        return os.getppid() != launcher
    if os.getppid() != launcher:   # checked after the open: the pidfd is of our parent, not of a reused pid
        os.close(pidfd)
        return True
    threading.Thread(target=end_after_grace, args=(pidfd, grace_s), daemon=True).start()
    return False
