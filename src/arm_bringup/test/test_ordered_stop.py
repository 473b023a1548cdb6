"""The end of a run with real processes (shells and Pythons that stop, hang, fail, or ignore the stop signal):
the order of the stops, the faults and notes of a shutdown, and the run's code after it
(arm_bringup.ordered_stop)."""
import signal
import subprocess
import sys
import time

import pytest

from arm_bringup import ordered_stop
from arm_bringup.ordered_stop import failed_in_shutdown, stop_in_order
from arm_bringup.run_process import RunProcess
from arm_common.errors import EXIT_CODE_FILE_VARIABLE, EXIT_NODE_FAILED, EXIT_RECORDING

# On SIGTERM: note the stop in the shared file `order`, then exit with CODE.
STOPS_WITH = "trap 'echo {name} >> {order}; exit {code}' TERM; sleep 30 & wait"
DEAF = "trap '' TERM USR1; sleep 30 & wait"                                    # nothing stops it but SIGKILL
ANNOUNCES_THEN_DEAF = f'echo 0 > "${EXIT_CODE_FILE_VARIABLE}"; ' + DEAF       # its work done, then the hang
QUICK = 0.6   # seconds each stop waits here (the launcher's is 10 s)


@pytest.fixture(autouse=True)
def quick_stops(monkeypatch):
    monkeypatch.setattr(ordered_stop, "STOP_TIMEOUT_S", QUICK)
    monkeypatch.setattr(ordered_stop, "STACKS_WAIT_S", 0.05)


def proc(tmp_path, name, script, nodes=None, argv=None):
    log, exit_file = tmp_path / f"{name}.log", tmp_path / f"{name}.exit_code"
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": ":".join(sys.path), EXIT_CODE_FILE_VARIABLE: str(exit_file)}
    with open(log, "wb") as out:
        popen = subprocess.Popen(argv or ["sh", "-c", script], stdout=out, stderr=subprocess.STDOUT, env=env,
                                 start_new_session=True)
    return RunProcess(name, tuple(nodes or (name,)), popen, log, exit_file=exit_file)


def stopping(tmp_path, name, code=0):
    return proc(tmp_path, name, STOPS_WITH.format(name=name, order=tmp_path / "order", code=code))


def settled(*procs):
    """Every shell has set its trap (a signal before that would end it as an untrapped one)."""
    time.sleep(0.3)
    return list(procs)


def order(tmp_path):
    return (tmp_path / "order").read_text().split()


def test_the_sim_stops_first_then_the_other_nodes_then_the_recorder(tmp_path):
    rec, ref, ctl, sim = (stopping(tmp_path, n) for n in ("recorder", "reference", "controller", "sim"))
    code, message, fault_at = stop_in_order(settled(rec, ref, ctl, sim), sim, rec, 0, "run complete", [])
    assert (code, message, fault_at) == (0, "run complete", None)
    assert order(tmp_path)[0] == "sim" and order(tmp_path)[-1] == "recorder"
    assert sorted(order(tmp_path)[1:3]) == ["controller", "reference"]
    assert all(p.asked_to_stop and p.exit_code == 0 for p in (rec, ref, ctl, sim))


def test_a_recorder_in_the_sims_process_is_stopped_once_last(tmp_path):
    both = proc(tmp_path, "composed", STOPS_WITH.format(name="composed", order=tmp_path / "order", code=0),
                nodes=("recorder", "sim"))
    ctl = stopping(tmp_path, "controller")
    code, message, _ = stop_in_order(settled(both, ctl), both, both, 0, "run complete", [])
    assert (code, message) == (0, "run complete") and order(tmp_path) == ["controller", "composed"]


def test_a_process_that_failed_by_itself_after_the_last_step_fails_the_run(tmp_path):
    rec, sim = stopping(tmp_path, "recorder"), stopping(tmp_path, "sim")
    ctl = proc(tmp_path, "controller", "echo a last word; exit 1")
    ctl.popen.wait()
    before = time.time()
    code, message, fault_at = stop_in_order(settled(rec, ctl, sim), sim, rec, 0, "run complete", [])
    assert code == EXIT_NODE_FAILED
    assert message == ("the sim completed every step; then\nnode 'controller' ended by itself during shutdown "
                       f"(after the last step): exit code 1; the last lines of its log {ctl.log}:\n"
                       "  | a last word")
    assert before <= fault_at <= time.time()


def test_a_process_that_fails_as_it_stops_is_named_as_it_stops(tmp_path):
    rec, sim, ctl = stopping(tmp_path, "recorder"), stopping(tmp_path, "sim"), stopping(tmp_path, "controller", 1)
    code, message, _ = stop_in_order(settled(rec, ctl, sim), sim, rec, 0, "run complete", [])
    assert code == EXIT_NODE_FAILED
    assert message == ("the sim completed every step; then\nnode 'controller' ended while it stopped during "
                       f"shutdown (after the last step): exit code 1; the last lines of its log {ctl.log}:\n"
                       "  | (empty)")


def test_only_the_recorder_failing_is_a_recording_fault(tmp_path):
    rec, sim = stopping(tmp_path, "recorder", 1), stopping(tmp_path, "sim")
    code, message, _ = stop_in_order(settled(rec, sim), sim, rec, 0, "run complete", [])
    assert code == EXIT_RECORDING and message.startswith(
        "the sim completed every step; then\nnode 'recorder' ended while it stopped during shutdown")


def test_a_recorder_that_ends_by_itself_with_0_is_no_fault_but_an_interrupted_one_is(tmp_path):
    rec, sim = proc(tmp_path, "recorder", "exit 0"), stopping(tmp_path, "sim")
    rec.popen.wait()
    assert stop_in_order(settled(rec, sim), sim, rec, 0, "run complete", [])[:2] == (0, "run complete")
    rec, sim = stopping(tmp_path, "recorder", 130), stopping(tmp_path, "sim")
    code, message, _ = stop_in_order(settled(rec, sim), sim, rec, 0, "run complete", [])
    assert code == EXIT_RECORDING
    assert message == ("the sim completed every step; then\nnode 'recorder' never recorded the sim's final status: "
                       f"the bag lacks the run's summary (its log {rec.log})")


def test_after_a_failed_or_interrupted_run_no_end_is_judged(tmp_path):
    for code, interrupted in ((EXIT_NODE_FAILED, []), (0, [signal.SIGINT])):
        rec, sim, ctl = stopping(tmp_path, "recorder", 130), stopping(tmp_path, "sim"), stopping(tmp_path, "c", 1)
        assert stop_in_order(settled(rec, ctl, sim), sim, rec, code, "before", interrupted) == (code, "before", None)
        assert all(p.exit_code is not None for p in (rec, ctl, sim))


def test_a_stopped_process_that_does_not_stop_is_killed_and_named_with_its_state(tmp_path):
    rec, sim, ctl = stopping(tmp_path, "recorder"), stopping(tmp_path, "sim"), proc(tmp_path, "controller", DEAF)
    settled()
    ctl.popen.send_signal(signal.SIGSTOP)
    t0 = time.monotonic()
    code, message, _ = stop_in_order([rec, ctl, sim], sim, rec, 0, "run complete", [])
    assert time.monotonic() - t0 >= QUICK
    assert code == EXIT_NODE_FAILED
    assert message == ("the sim completed every step; then\nnode 'controller' did not stop within 0.6 s of the "
                       "stop signal (process state T: SIGSTOP): killed")
    assert ctl.popen.returncode == -signal.SIGKILL and order(tmp_path) == ["sim", "recorder"]


def test_a_hung_process_is_asked_for_its_stacks_then_killed(tmp_path):
    rec, sim, ctl = stopping(tmp_path, "recorder"), stopping(tmp_path, "sim"), proc(tmp_path, "controller", DEAF)
    code, message, _ = stop_in_order(settled(rec, ctl, sim), sim, rec, 0, "run complete", [])
    assert code == EXIT_NODE_FAILED
    assert message.endswith(f"did not stop within 0.6 s of the stop signal (its threads' stacks are at the end "
                            f"of its log {ctl.log}): killed")


def test_a_second_signal_kills_every_process_at_once(tmp_path):
    rec, sim = proc(tmp_path, "recorder", DEAF), proc(tmp_path, "sim", DEAF)
    t0 = time.monotonic()
    code, message, fault_at = stop_in_order(settled(rec, sim), sim, rec, 130, "interrupted by SIGINT",
                                            [signal.SIGINT, signal.SIGINT])
    assert time.monotonic() - t0 < QUICK
    assert (code, fault_at) == (130, None)
    assert message == "interrupted by SIGINT\na second signal: every process was killed at once"
    assert rec.popen.returncode == sim.popen.returncode == -signal.SIGKILL


def test_a_failure_already_known_keeps_its_code_and_adds_nothing(tmp_path):
    rec, sim = stopping(tmp_path, "recorder"), stopping(tmp_path, "sim")
    assert stop_in_order(settled(rec, sim), sim, rec, 3, "sim diverged", []) == (3, "sim diverged", None)


@pytest.mark.parametrize("code, asked, is_rec, failed", [
    (None, False, False, False), (0, True, False, False), (130, True, False, False), (1, True, False, True),
    (0, False, False, True), (0, False, True, False), (1, False, True, True)])
def test_what_counts_as_failing_in_shutdown(tmp_path, code, asked, is_rec, failed):
    p = proc(tmp_path, "p", "exit 0")
    p.popen.wait()
    p.popen.returncode, p.asked_to_stop = code, asked
    other = proc(tmp_path, "other", "exit 0")
    assert failed_in_shutdown(p, p if is_rec else other) is failed
    other.popen.wait()


# A Python child as a node is: deaf to SIGTERM, its stacks on SIGUSR1 (node_runtime.dump_stacks_on_request); the
# first announces its code as run_node does before the middleware's release, then hangs there.
PY_DEAF = ("import faulthandler, signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); "
           "faulthandler.register(signal.SIGUSR1, all_threads=True); ")
HANGS_IN_RELEASE = PY_DEAF + "from arm_common.errors import announce_exit_code; announce_exit_code(0); time.sleep(60)"
HANGS_BEFORE = PY_DEAF + "time.sleep(60)"
PY_STOPS = "import signal, sys, time; signal.signal(signal.SIGTERM, lambda *a: sys.exit(0)); time.sleep(60)"


def stopped_python(tmp_path, node_code):
    sim, rec, node = (proc(tmp_path, name, "", argv=[sys.executable, "-c", code]) for name, code in
                      (("sim", PY_STOPS), ("recorder", PY_STOPS), ("controller", node_code)))
    time.sleep(1.0)   # every child past its imports, its SIGTERM handler set (the hanging one announced)
    code, message, _ = stop_in_order([rec, node, sim], sim, rec, 0, "run complete", [])
    return code, message, node


def test_a_hang_in_the_release_after_the_work_is_said_and_keeps_the_code(tmp_path):
    code, message, node = stopped_python(tmp_path, HANGS_IN_RELEASE)
    assert (code, message) == (0, "run complete\nnode 'controller' hung releasing the middleware after its work "
                                  f"was done (exit code 0) (its threads' stacks are at the end of its log {node.log}): "
                                  "killed after 0.6 s")
    assert node.popen.returncode == -9 and node.exit_code == 0
    assert "Current thread" in node.log.read_text() or "Thread 0x" in node.log.read_text()


def test_a_hang_before_the_work_is_done_is_a_fault(tmp_path):
    code, message, node = stopped_python(tmp_path, HANGS_BEFORE)
    assert code == EXIT_NODE_FAILED
    assert "node 'controller' did not stop within 0.6 s of the stop signal" in message
    assert node.exit_code == -9
