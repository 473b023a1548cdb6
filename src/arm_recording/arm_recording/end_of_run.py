"""When the recorder may close its bag, without ROS.

The recording ends when the simulator has reported the end of the run (its final /diagnostics status carries
`exit_code`) and every node of the run has left the graph, or when a signal asked it to stop. Either way it
closes only after DRAIN_QUIET_S without a message (after a signal, counted from the signal), so that what is
still queued is written first. Composed in one process, the publishers stay until the recorder is done, so it
does not wait for them to leave. Without the run's node list (a bare `recorder`), any publisher of a recorded
topic holds it open.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable

DRAIN_QUIET_S = 0.3


class EndOfRun:
    def __init__(self, run_nodes: Iterable[str], wait_for_publishers: bool, now: float):
        self.run_nodes, self.wait_for_publishers = set(run_nodes), wait_for_publishers
        self.run_ended = False         # the sim's final status arrived
        self.stop_requested = False
        self.interrupted = False       # by a signal: exit code 130
        self.last_message = now        # the writer sets it on every message

    def on_status(self, name: str, keys: Iterable[str]) -> None:
        """A /diagnostics status: the sim's final one (it carries exit_code) ends the run."""
        if name == "sim" and "exit_code" in keys:
            self.run_ended = True

    def on_signal(self, now: float) -> None:
        self.interrupted = self.stop_requested = True
        # The drain counts from the signal: a recorder starved of CPU until now has not yet taken what DDS
        # queued for it, and its last message may be long past (a run killed in its first steps lost them).
        self.last_message = max(self.last_message, now)

    def publishers_left(self, graph_nodes: Callable[[], Iterable[str]], any_publisher: Callable[[], bool]) -> bool:
        """Whether a publisher of the run is still there: a node of the run in the graph (another participant
        publishing must not hold the recorder), or without the node list any publisher of a recorded topic."""
        if not self.wait_for_publishers:
            return False
        if self.run_nodes:
            return bool(self.run_nodes & set(graph_nodes()))
        return any_publisher()

    def may_close(self, now: float, graph_nodes: Callable[[], Iterable[str]],
                  any_publisher: Callable[[], bool]) -> bool:
        ended = self.stop_requested or (self.run_ended and not self.publishers_left(graph_nodes, any_publisher))
        return ended and now - self.last_message > DRAIN_QUIET_S

    @property
    def exit_code(self) -> int:
        """130 when a signal cut the run short; 0 when the run had ended (`ros2 launch` stops every node
        with SIGINT once the sim exits: the recording is complete)."""
        return 130 if self.interrupted and not self.run_ended else 0
