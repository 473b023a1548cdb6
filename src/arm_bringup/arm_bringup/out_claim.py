"""A run's hold on its bag directory: a second run with the same --out is refused before it touches anything."""
from __future__ import annotations

import fcntl
import os
from pathlib import Path

from arm_bringup.launch_error import LaunchError
from arm_common.errors import EXIT_BAD_INPUT


class OutClaim:
    """A flock on `.<bag>.lock` beside the bag for the length of the run, released even if the launcher is killed.

    Raises
    ------
    LaunchError
        Exit code 2, when another run holds the claim (also before it has created the bag) or the bag exists.
    """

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
        """Unlock, and remove the lock file unless another run's file has replaced it meanwhile."""
        try:
            if os.stat(self.path).st_ino == os.fstat(self._handle.fileno()).st_ino:
                self.path.unlink()
        except OSError:
            pass
        self._handle.close()
