"""A sweep's runs, each `arm run` in a process of its own, forked from a warm server.

Starting Python and importing the command line, numpy, the analysis and matplotlib cost about a second of CPU
for every run of a sweep (0.4 s before the launch, 0.45 s of matplotlib before the figures, the interpreter's
teardown after them). A forkserver (multiprocessing's) imports them once for the worker process that starts
the runs, and each run is a fork of it: a process of its own in a session of its own, with its own environment
and log, which runs `arm run` as the command line would (arm_bringup.run_command). The server is single-threaded and
holds no DDS participant: the command line does not initialise rclpy (its nodes run in their own processes).
A worker that is itself a daemonic process (a cluster worker under its nanny) may not fork children that way:
there a run starts as `python -m arm_bringup.run_server run ...`, cold.
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import subprocess
import sys
import threading
import warnings
from pathlib import Path

from arm_bringup import container_fork, run_command
from arm_common.errors import run_guarded

# What every run imports before it draws its figures (the command line brings the report writer; a system's own
# report module loads in the run), and what its containers load (they start as forks: container_fork).
PRELOAD = ["arm_bringup.run_server", "arm_bringup.run_command", "arm_analysis.recording", "matplotlib.figure",
           "matplotlib.backends.backend_agg", "arm_bringup.warm_containers"]
# multiprocessing prepares each forked run by running the sweep's main module (`python -m arm_bringup.cli`) again
# as `__mp_main__`; the server has it imported, which runpy would warn about on the sweep's stderr once a run.
# This module is preloaded, so the server holds the filter and its forks inherit it.
warnings.filterwarnings("ignore", message=r"'arm_bringup\.cli' found in sys\.modules", category=RuntimeWarning)

_context = None
_context_lock = threading.Lock()   # the sweep's worker threads start runs at once


def _forkserver():
    global _context
    with _context_lock:
        if _context is None:
            context = multiprocessing.get_context("forkserver")
            context.set_forkserver_preload(PRELOAD)
            _context = context
    return _context


def start(argv: list[str], log: Path, env: dict):
    """`arm run <argv>` in a process of its own writing its stdout and stderr to `log`; wait with `join(timeout)`,
    stop it with SIGINT to its `pid`, read `exitcode` (None while it runs; negative: the signal that ended it)."""
    if multiprocessing.current_process().daemon:
        with open(log, "ab") as out:
            return _Cold(subprocess.Popen([sys.executable, "-m", "arm_bringup.run_server", *argv], stdout=out,
                                          stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env,
                                          start_new_session=True))
    process = _forkserver().Process(target=_forked, args=(list(argv), str(log), dict(env)), daemon=False)
    process.start()
    return process


class _Cold:
    """A run started as a new interpreter, with the Process methods the sweep uses."""

    def __init__(self, popen: subprocess.Popen):
        self._popen, self.pid = popen, popen.pid

    def join(self, timeout: float | None = None) -> None:
        try:
            self._popen.wait(timeout)
        except subprocess.TimeoutExpired:
            pass

    @property
    def exitcode(self) -> int | None:
        return self._popen.poll()


def _forked(argv: list[str], log: str, env: dict) -> None:
    parent = os.getppid()
    container_fork.detach(Path(log), env, append=True)   # the launcher stops the run's nodes on SIGINT
    container_fork.enable()
    _arm(argv, parent)


def _arm(argv: list[str], parent: int) -> None:
    """`arm run <argv>`, dying with `parent` (the server, or the worker that started it cold)."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)   # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass   # not Linux: the run outlives a killed sweep, and its retry still gets a fresh folder
    if os.getppid() != parent:
        os._exit(130)   # the parent died before the signal was armed
    code = run_guarded("run", lambda: run_command.cmd_run(run_command.parser().parse_args(argv)))
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)   # as the command line itself: no teardown of what was imported


if __name__ == "__main__":
    _arm(sys.argv[1:], int(os.environ.get("ARM_SWEEP_PARENT", os.getppid())))
