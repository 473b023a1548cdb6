"""The simulator's supervision of a run, without ROS: when step 0 may go, when to re-send, when to give up.

Start: step 0 waits until every node of `wait_for` has announced itself (arm_common.readiness), every writer
and reader of those nodes and of the sim has matched what they declare, the command topic has a publisher and
/joint_states a subscriber, and then `settle_s` more. Nodes started by hand (`wait_for` is AUTO) name no run:
step 0 then waits for every node that has announced itself, until they close the loop (each topic one of them
reads has a writer among them, `arm_common.readiness.open_inputs`) and a recorder is among them. If that never holds within `start_timeout_s`, the run
ends. Once running, a step without a command is re-sent after `retransmit_s`,
again after 2·`retransmit_s`, 3·... (downstream nodes answer a re-sent state from their cache), and the run
ends after `answer_timeout_s`. In real time neither applies once the wall clock ticks: the run ends a moment
after the last tick (`close_after`). Every decision is a function of the monotonic time and what the node
observed, so the node only acts on it.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable

from arm_common.errors import EXIT_NODE_FAILED
from arm_common.readiness import Announcement, open_inputs, unmatched_endpoints

START, RETRANSMIT, NEVER_READY, NO_ANSWER, CLOSE = "start", "retransmit", "never_ready", "no_answer", "close"
EXIT_NO_ANSWER = EXIT_NODE_FAILED   # the run ends for a node that does not answer
PROGRESS_EVERY_S = 5.0   # the default: a line every few seconds under `ros2 launch` or `ros2 run`
END_OF_RUN = "end of run: exit"   # the line the sim prints when it ends the run (the launcher reads it)
AUTO = "auto"          # wait_for_nodes of a sim started by hand: whoever announces, once they close the loop
RECORDER = "recorder"  # the node an AUTO start waits for besides the loop: a run is recorded from step 0


class Supervisor:
    def __init__(self, wait_for: Iterable[str], settle_s: float, start_timeout_s: float, retransmit_s: float,
                 answer_timeout_s: float, now: float, command_topic: str = "/arm/motor_command",
                 progress_every_s: float = PROGRESS_EVERY_S):
        self.wait_for, self.command_topic = tuple(wait_for), command_topic
        self.progress_every_s = progress_every_s
        self.announced: dict[str, Announcement] = {}   # every node's latest announcement (arm_common.readiness)
        self.endpoints_waiting: dict = {}      # what the last readiness check found unmatched
        self.settle_s, self.start_timeout_s = settle_s, start_timeout_s
        self.retransmit_s, self.answer_timeout_s = retransmit_s, answer_timeout_s
        self.created_at = self.last_report = now
        self.ready_at: float | None = None     # when the loop first was ready (step 0 follows after the settle)
        self.started_at: float | None = None   # step 0's wall time; in real time, the wall clock's start
        self.last_progress = now
        self.retries = 0                       # re-sends of the current step's state
        self.free_running = False              # real time: the wall clock ticks, nothing is waited for
        self.closing_at: float | None = None

    @classmethod
    def from_config(cls, c: dict, now: float, command_topic: str) -> "Supervisor":
        """From the sim's parameters (arm_sim.parameters)."""
        return cls([n.strip() for n in c["wait_for_nodes"].split(",") if n.strip()], c["start_settle_s"], c["start_timeout_s"],
                   c["retransmit_s"], c["answer_timeout_s"], now, command_topic,
                   c.get("progress_every_s", PROGRESS_EVERY_S))

    @property
    def started(self) -> bool:
        return self.started_at is not None

    def loop_ready(self, command_publishers: int, state_subscribers: int, own: tuple[str, Announcement]) -> bool:
        """Every awaited node announced, every writer and reader of theirs and of the sim (`own`: its name and
        what it would announce) matched what the nodes declare, a publisher of the command and a subscriber of the
        state matched (nothing awaited: ready at once)."""
        if not self.wait_for:
            return True
        name, announcement = own
        awaited = [n for n in self.awaited if n != name]   # the sim hears its own announcement too
        if not all(n in self.announced for n in awaited) or command_publishers < 1 or state_subscribers < 1:
            return False
        announced = {**self.announced, name: announcement}
        self.endpoints_waiting = unmatched_endpoints(announced, [*awaited, name])
        if self.auto:
            self.endpoints_waiting.update(open_inputs(announced, observers=(RECORDER,)))
        return not self.endpoints_waiting

    @property
    def auto(self) -> bool:
        """Started by hand: the run is whoever announces (AUTO)."""
        return self.wait_for == (AUTO,)

    @property
    def awaited(self) -> tuple[str, ...]:
        """The nodes step 0 waits for: those named, or (AUTO) a recorder and every node announced so far."""
        if not self.auto:
            return self.wait_for
        return (RECORDER, *sorted(n for n in self.announced if n != RECORDER))

    def poll(self, now: float, ready: Callable[[], bool]) -> str | None:
        """What to do now: START (publish step 0), RETRANSMIT (the current state again), NEVER_READY,
        NO_ANSWER (end the run), CLOSE (a real-time run is over), or None. `ready()` (the graph's state, see
        `loop_ready`) is asked only while the start waits for it."""
        if not self.started:
            if self.ready_at is None and ready():
                self.ready_at = now
            if self.ready_at is not None and now - self.ready_at >= self.settle_s:
                self.started_at = self.last_progress = now
                return START
            if self.ready_at is None and now - self.created_at > self.start_timeout_s:
                return NEVER_READY
            return None
        if self.free_running:
            return CLOSE if self.closing_at is not None and now >= self.closing_at else None
        idle = now - self.last_progress
        if idle > self.answer_timeout_s:
            return NO_ANSWER
        if idle > self.retransmit_s * (1 + self.retries):
            self.retries += 1
            return RETRANSMIT
        return None

    def progressed(self, now: float) -> None:
        """A step was integrated: the timeouts count from now."""
        self.last_progress, self.retries = now, 0

    def free_run(self, now: float) -> None:
        """Real time: the wall clock starts now, when step 0 is answered; the ticks replace the timeouts.

        Only now is every node of the loop matched and answering: a clock started at the graph's readiness
        would run the arm open-loop while a slow controller still starts, and the driver's watchdog, armed
        by the first answered step, would not cover it."""
        self.started_at, self.free_running = now, True

    def close_after(self, now: float, delay_s: float) -> None:
        self.closing_at = now + delay_s

    def progress_due(self, now: float) -> bool:
        """Once started, True every `progress_every_s` (the launcher reads the progress lines)."""
        if not self.started or now - self.last_report <= self.progress_every_s:
            return False
        self.last_report = now
        return True

    def wall_s(self, now: float) -> float:
        return 0.0 if self.started_at is None else now - self.started_at

    def ending(self, action: str, t: float, graph_nodes: Iterable[str]) -> tuple[int, str]:
        """The run's end (exit code, message) for NEVER_READY, NO_ANSWER or CLOSE, stuck at simulated time `t`;
        `graph_nodes`: the node names in the ROS graph now (who left it)."""
        if action == NEVER_READY:
            return never_ready(self.awaited, set(self.announced), graph_nodes, self.endpoints_waiting)
        if action == NO_ANSWER:
            return no_answer(self.command_topic, t, self.answer_timeout_s, self.awaited, graph_nodes)
        return 0, "run complete (realtime)"


# -- how a run ends: (exit code, message) ----------------------------------------------------------------
def never_ready(wait_for: Iterable[str], announced: set[str], graph_nodes: Iterable[str],
                endpoints_waiting: dict | None = None) -> tuple[int, str]:
    missing = set(wait_for) - set(announced)
    if not missing and endpoints_waiting:
        unmatched = ", ".join(f"{where} ({what})" for where, what in endpoints_waiting.items())
        return EXIT_NO_ANSWER, f"endpoints never matched: {unmatched}"
    absent = sorted(missing - set(graph_nodes))
    return EXIT_NO_ANSWER, (f"nodes never ready: {', '.join(sorted(missing))} (not in the graph: "
                            f"{', '.join(absent) or 'none'})")


def no_answer(topic: str, t: float, timeout_s: float, wait_for: Iterable[str],
              graph_nodes: Iterable[str]) -> tuple[int, str]:
    gone = sorted(set(wait_for) - set(graph_nodes))
    who = f"nodes gone: {', '.join(gone)}" if gone else "every node is still in the graph"
    return EXIT_NO_ANSWER, f"no command on {topic} for t={t:.6f} s within {timeout_s} s ({who})"


def watchdog_ended(silent: Iterable[str], t: float) -> tuple[int, str]:
    """The driver's flagged safe command for the step at `t` was applied."""
    return EXIT_NO_ANSWER, (f"{', '.join(silent)} stopped answering: the driver's watchdog sent the safe "
                            f"command for t={t:.6f} s; run ended")


def run_summary(steps: int, final_stamp_ns: int, wall_s: float, code: int) -> dict:
    """The head of the sim's final /diagnostics values (the reports read them)."""
    return {"steps": steps, "final_stamp_ns": final_stamp_ns, "wall_s": f"{wall_s:.3f}",
            "steps_per_s": f"{steps / wall_s:.1f}" if wall_s > 0 else "0", "exit_code": code}
