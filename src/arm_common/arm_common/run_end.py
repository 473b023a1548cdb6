"""A node started by hand (`ros2 run`, or `ros2 launch` without its shutdown) ends once the run has, so that no
run leaves a process behind whoever started it. Without ROS: the node feeds it the /diagnostics statuses it
reads and asks it, on a timer, whether it is time.

The sim ends every run with a final /diagnostics status of its own that carries `exit_code` (the status the
recorder and `arm watch` end on as well). `GRACE_S` later (wall-clock seconds) the node ends, exit code 0: the
sim has by then waited for its subscribers' acknowledgements (3 s at most) and exited, and a launcher, had there
been one, would have stopped the node already. Under `arm run` the launcher stops every node itself, in order
(arm_common.launcher_death), and nothing here applies.
"""
from __future__ import annotations

from collections.abc import Iterable

SIM = "sim"
END_KEY = "exit_code"
GRACE_S = 5.0


def is_end_of_run(name: str, keys: Iterable[str]) -> bool:
    """Whether a /diagnostics status is the sim's final one."""
    return name == SIM and END_KEY in keys


class EndAfterRun:
    """When a node started by hand ends: `GRACE_S` after the sim's final status first arrived."""

    def __init__(self, grace_s: float = GRACE_S):
        self.grace_s = grace_s
        self.run_ended_at: float | None = None   # monotonic [s]

    def on_status(self, name: str, keys: Iterable[str], now: float) -> None:
        if self.run_ended_at is None and is_end_of_run(name, keys):
            self.run_ended_at = now

    def due(self, now: float) -> bool:
        return self.run_ended_at is not None and now - self.run_ended_at >= self.grace_s
