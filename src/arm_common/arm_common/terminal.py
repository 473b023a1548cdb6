"""A process's terminal after it hung up (SIGHUP: its window closed): writes to it fail (EIO), so a process that
goes on to stop in order first points its output elsewhere."""
from __future__ import annotations

import os
import stat


def leave_terminal(fds=(1, 2)) -> None:
    """Point those of `fds` that are a terminal at /dev/null: once the terminal has hung up, a write to it
    fails, and a progress line must not end an ordered stop in the middle."""
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in fds:
            try:
                if stat.S_ISCHR(os.fstat(fd).st_mode):
                    os.dup2(null, fd)
            except OSError:
                pass   # not open: nothing to write to
    finally:
        os.close(null)
