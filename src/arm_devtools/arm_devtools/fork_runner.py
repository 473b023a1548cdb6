"""pytest runs forked from a warm process: the runner `arm test --mutation` hands mutmut, one run per mutant.

    python fork_runner.py serve SOCKET            # imports pytest and the third-party libraries, then waits
    python -S fork_runner.py run SOCKET ARGS...   # pytest ARGS in a fork of the server: exit 0 passed, 1 not

Most of a mutant's test run is the interpreter starting and importing numpy, scipy, pinocchio and pytest; the
server pays that once, and each run is a fork of it, so each starts from the same clean state. The server never
imports a project module (`serve` refuses to start if one got in), so every run imports the mutated source
afresh. Each fork leads a process group of its own; when the client goes (mutmut's timeout kills it), the whole
group is killed. Both ends are run as this file's path, never imported from the tree being mutated.
"""
from __future__ import annotations

import json
import os
import select
import signal
import socket
import sys

PRELOAD = ("pytest", "hypothesis", "numpy", "scipy.linalg", "scipy.integrate", "scipy.interpolate",
           "scipy.optimize", "scipy.signal", "control", "yaml", "mcap.reader", "mcap.writer", "rosbags.rosbag2",
           "rosbags.typesys", "pinocchio", "matplotlib.pyplot")
PROJECT_PREFIX = "arm_"
POLL_S = 0.01


def preload(names=PRELOAD) -> list[str]:
    """Import what the tests import at every run but never change; the names that are not installed."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    missing = []
    for name in names:
        try:
            __import__(name)
        except ImportError:
            missing.append(name)
    return missing


def project_modules(modules) -> list[str]:
    """The project's modules among `modules` (names): a server holding one would hide its mutants."""
    return sorted(m for m in modules if m.startswith(PROJECT_PREFIX))


def exit_code(status: int) -> int:
    """A run's verdict from its wait status: 0 when pytest passed, 1 for anything else (mutmut's kill)."""
    return 0 if os.waitstatus_to_exitcode(status) == 0 else 1


def run_tests(args: list[str]) -> int:
    """In the fork: pytest `args` with no output, as the leader of its own process group."""
    os.setpgid(0, 0)
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    import pytest
    try:
        return int(pytest.main(args))
    except BaseException:   # a mutant that breaks pytest itself is a failed run
        return 3


def supervise(pid: int, conn: socket.socket) -> int | None:
    """Wait for the fork `pid`; its verdict, or None when the client hung up first (its group is then killed)."""
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return exit_code(status)
        readable, _, _ = select.select([conn], [], [], POLL_S)
        if readable and not conn.recv(1):
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(pid, 0)
            return None


def serve(path: str) -> None:
    sys.path[0] = os.getcwd()   # as `python -m pytest` has it, not this file's folder
    preload()
    held = project_modules(sys.modules)
    if held:
        sys.exit(f"fork_runner: the server imported project modules ({', '.join(held)}): refusing to serve")
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(path)
    server.listen(1)
    while True:
        conn, _ = server.accept()
        with conn:
            args = json.loads(conn.makefile().readline())
            pid = os.fork()
            if pid == 0:
                server.close()
                os._exit(run_tests(args))
            verdict = supervise(pid, conn)
            if verdict is not None:
                conn.sendall(f"{verdict}\n".encode())


def run(path: str, args: list[str]) -> int:
    """The client: the verdict of pytest `args` run by the server at `path` (1 without one)."""
    client = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        client.connect(path)
        client.sendall((json.dumps(args) + "\n").encode())
        reply = client.makefile().readline()
    except OSError:   # no server, or it went without a verdict
        return 1
    return 0 if reply.strip() == "0" else 1


def main(argv: list[str]) -> int:
    if len(argv) >= 2 and argv[0] == "serve":
        serve(argv[1])
        return 0
    if len(argv) >= 2 and argv[0] == "run":
        return run(argv[1], argv[2:])
    print(__doc__.splitlines()[2].strip(), file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
