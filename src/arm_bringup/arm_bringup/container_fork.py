"""A container (`composed`) started as a fork of a warm `arm run` rather than as a new interpreter.

A sweep's runs are forks of a server that has imported the command line (arm_bringup.run_server). Their
container would still start cold: Python, rclpy, numba and its cached kernels, the nodes' modules, about
1.8 s of CPU a run before step 0. The server also imports `arm_bringup.warm_containers`, and an `arm run` forked
from it starts each container as a fork of itself: the child becomes what `composed --manifest` would be (a
session of its own, its log as stdout and stderr, the run's environment) and runs the same
`arm_bringup.composed.main`. rclpy is imported, never initialised, before the fork: the container's DDS
participant is its own. The fork dies with the launcher as a new process would (arm_common.launcher_death: its
parent-death signal is armed at once, its pidfd watch once the container starts). Only a single-threaded launcher forks (a thread holding a lock at the fork would
leave it held in the child); elsewhere, and for a process of one node, `subprocess.Popen` starts it as before.
"""
from __future__ import annotations

import gc
import os
import signal
import sys
import threading
from pathlib import Path

from arm_common.errors import EXIT_INTERRUPTED, EXIT_NODE_FAILED
from arm_common.launcher_death import arm_parent_death

_enabled = False
# The container's first line in its log, then the pid of the `arm run` it is a fork of.
FORKED = "container: a fork of the warm arm run"


def enable() -> None:
    """This process has the container's modules imported (the run server's fork): its containers fork."""
    global _enabled
    _enabled = True


def available() -> bool:
    return _enabled and threading.active_count() == 1


class ForkedContainer:
    """A forked container with the `subprocess.Popen` surface the launcher uses: pid, poll, wait, returncode
    (negative: the signal that ended it)."""

    def __init__(self, pid: int):
        self.pid, self.returncode = pid, None

    def poll(self) -> int | None:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid == self.pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self) -> int:
        if self.returncode is None:
            self.returncode = os.waitstatus_to_exitcode(os.waitpid(self.pid, 0)[1])
        return self.returncode


def start(manifest: Path, log: Path, env: dict) -> ForkedContainer:
    """`composed --manifest <manifest>` as a fork, with its output in `log` and `env` as its environment."""
    sys.stdout.flush()
    sys.stderr.flush()
    launcher = os.getpid()
    pid = os.fork()
    if pid:
        return ForkedContainer(pid)
    code = EXIT_NODE_FAILED
    arm_parent_death()
    if os.getppid() != launcher:   # the launcher died before the signal was armed
        os._exit(EXIT_INTERRUPTED)
    try:
        gc.freeze()   # what the launcher made is never scanned by the container's collections
        detach(log, env)
        print(f"{FORKED} {os.getppid()}")
        from arm_bringup import composed
        composed.main(["--manifest", str(manifest)])   # ends the process with the container's exit code
    except SystemExit as end:
        code = end.code if isinstance(end.code, int) else EXIT_NODE_FAILED
    except BaseException:   # noqa: BLE001 - the child must never return into the launcher's code
        import traceback
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def detach(log: Path, env: dict, append: bool = False) -> None:
    """Make this fresh fork what Popen(start_new_session=True, stdin=DEVNULL, stdout=log, stderr=STDOUT, env=env)
    makes a new process: a session of its own, a new interpreter's signal handlers, its output in `log`."""
    os.setsid()
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    out = os.open(log, os.O_WRONLY | os.O_CREAT | (os.O_APPEND if append else os.O_TRUNC), 0o644)
    null = os.open(os.devnull, os.O_RDONLY)
    for fd, target in ((null, 0), (out, 1), (out, 2)):
        os.dup2(fd, target)
    os.close(out)
    os.close(null)
    os.environ.clear()
    os.environ.update(env)
    # Whoever reads the log reads it as it is written (PYTHONUNBUFFERED's effect on a new interpreter).
    sys.stdout = open(1, "w", buffering=1, errors="backslashreplace", closefd=False)
    sys.stderr = open(2, "w", buffering=1, errors="backslashreplace", closefd=False)
