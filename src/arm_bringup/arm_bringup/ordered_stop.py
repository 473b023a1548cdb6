"""The end of a run: what still runs is stopped in order, the sim first (the loop), then the other nodes, and the
recorder last, which drains its queue and closes the bag.

Every process gets `STOP_TIMEOUT_S` after the launcher's stop signal (SIGTERM to its process group). One that is
still there is asked for its threads' stacks (into its log), then killed and named; one that had announced its
exit code first only hung releasing the middleware after its work was done, which is said but is no fault.
After a run the sim completed, a process that ends badly is named as it ends (pidfds: at once), and the run
fails with it (exit 5 when only the recorder failed, else 4). A second SIGINT/SIGTERM while stopping kills
every process at once.
"""
from __future__ import annotations

import time

from arm_bringup.process_watch import STOP_TIMEOUT_S, ProcessWatch, describe_exit, indent, is_stopped
from arm_common.errors import (EXIT_INTERRUPTED, EXIT_NODE_FAILED, EXIT_RECORDING, STACKS_SIGNAL,
                                announced_exit_code)

STACKS_WAIT_S = 0.5   # for a process that did not stop to write its stacks before it is killed


def failed_in_shutdown(p, rec) -> bool:
    """Whether process `p` ended badly after the sim's end: by itself (only the recorder may, with 0), or
    otherwise than as the launcher's stop signal makes it end."""
    if p.exit_code is None or p.stopped_as_asked():
        return False
    return not (p is rec and p.exit_code == 0)


class OrderedStop:
    """The stop of one run's processes, and the faults and notes it finds.

    Parameters
    ----------
    procs : list of arm_bringup.run_process.RunProcess
        Every process of the run; `sim` and `rec` are those of the sim and of the recorder (maybe one).
    judged : bool
        Whether an end is a fault: only after a run that ended well and was not interrupted.
    interrupted : list
        The signals the launcher has received (a second one stops every wait).
    """

    def __init__(self, procs: list, sim, rec, judged: bool, interrupted: list):
        self.procs, self.sim, self.rec, self.judged, self.interrupted = procs, sim, rec, judged, interrupted
        self.faults: list[str] = []
        self.notes: list[str] = []     # said, not faults: a release of the middleware that hung after the work
        self.noticed: list[float] = []
        self.faulty: list = []
        self.killed: list = []         # by the stop, after its time-out: named there, not judged by its end
        self.watch = ProcessWatch([p for p in procs if p.popen.poll() is None])

    @property
    def killed_at_once(self) -> bool:
        return len(self.interrupted) >= 2

    def fault(self, p, text: str) -> None:
        self.faults.append(text)
        self.noticed.append(time.time())
        self.faulty.append(p)

    def judge(self, p) -> None:
        """Name `p`, which has ended, when its end is a fault."""
        if self.judged and p is not self.sim and p not in self.killed and failed_in_shutdown(p, self.rec):
            how = "by itself" if not p.asked_to_stop else "while it stopped"
            self.fault(p, f"{p.label} ended {how} during shutdown (after the last step): "
                          f"{describe_exit(p.popen.returncode)}; the last lines of its log {p.log}:\n"
                          f"{indent(p.tail(5))}")

    def wait(self, group: list, timeout_s: float) -> None:
        """Until every process of `group` has ended, `timeout_s` has passed, or a second signal came."""
        deadline = time.monotonic() + timeout_s
        while (any(p.popen.returncode is None for p in group) and time.monotonic() < deadline
               and not self.killed_at_once):
            for p in self.watch.wait(min(0.1, max(0.0, deadline - time.monotonic()))):
                self.judge(p)

    def stop(self, group: list) -> None:
        """The stop signal to every process of `group`, then SIGKILL to those still there after the time-out."""
        timeout_s = STOP_TIMEOUT_S
        for p in group:
            p.ask_to_stop()
        self.wait(group, timeout_s)
        for p in group:
            if p.popen.returncode is None:
                if not self.killed_at_once:
                    self.name_the_hung(p, timeout_s)
                self.killed.append(p)
                p.kill()

    def name_the_hung(self, p, timeout_s: float) -> None:
        """Say where a process that did not stop hangs (its stacks into its log), and whether that is a fault."""
        if is_stopped(p.popen.pid):
            state = " (process state T: SIGSTOP)"
        else:
            p.signal(STACKS_SIGNAL)
            time.sleep(STACKS_WAIT_S)
            state = f" (its threads' stacks are at the end of its log {p.log})"
        p.announced = announced_exit_code(p.exit_file)
        if p.announced is not None:   # its work was done (the bag, the nodes closed): only the release hung
            self.notes.append(f"{p.label} hung releasing the middleware after its work was done (exit code "
                              f"{p.exit_code}){state}: killed after {timeout_s:g} s")
        else:
            self.fault(p, f"{p.label} did not stop within {timeout_s:g} s of the stop signal{state}: killed")

    def run(self) -> None:
        """Stop the sim, the other nodes, then the recorder."""
        try:
            for p in self.procs:      # those that ended between the supervision's last look and now
                if p.popen.returncode is not None and p is not self.sim:
                    self.judge(p)
            if self.sim is not self.rec:
                self.stop([self.sim])
            self.stop([p for p in self.procs if p is not self.rec and p is not self.sim])
            if self.rec.popen.returncode is None:
                self.stop_recorder()
            for p in self.watch.wait(0.0):   # ended, and reaped by a signal's poll() before the watch saw them
                self.judge(p)
        finally:
            self.watch.close()

    def stop_recorder(self) -> None:
        """Every publisher has exited, its subscribers' acknowledgements awaited: nothing more can come. The
        recorder drains its queue and closes the bag (it need not see them leave the DDS graph)."""
        self.stop([self.rec])
        if self.judged and self.rec.exit_code == EXIT_INTERRUPTED:
            self.fault(self.rec, f"{self.rec.label} never recorded the sim's final status: the bag lacks the run's "
                                 f"summary (its log {self.rec.log})")

    def outcome(self, code: int, message: str) -> tuple[int, str, float | None]:
        """The run's (exit code, message, wall time its first shutdown fault was known or None), given how it
        ended before the stop."""
        if self.killed_at_once:
            return EXIT_INTERRUPTED, message + "\na second signal: every process was killed at once", None
        if self.faults:
            if code == 0:   # only the recorder failed: a recording fault (5), else a node failed (4)
                code = EXIT_RECORDING if all(p is self.rec for p in self.faulty) else EXIT_NODE_FAILED
                message = "the sim completed every step; then"
            message += "\n" + "\n".join(self.faults)
        message += "".join(f"\n{note}" for note in self.notes)
        return code, message, min(self.noticed) if self.noticed else None


def stop_in_order(procs: list, sim, rec, code: int, message: str, interrupted: list) -> tuple[int, str, float | None]:
    """Stop what still runs of a run that ended with (`code`, `message`); the run's code and message then, and
    the wall time the first fault of the shutdown was known (None: there was none)."""
    stop = OrderedStop(procs, sim, rec, judged=code == 0 and not interrupted, interrupted=interrupted)
    stop.run()
    return stop.outcome(code, message)
