"""A process whose work is done but whose middleware release hangs (Fast DDS, rarely, in a participant's or a
QoS event's destruction) is killed without failing the run, and keeps the exit code it announced; one that
hangs before announcing is still a fault (arm_bringup.launcher._stop_in_order, with real processes)."""
import subprocess
import sys
import time

from arm_bringup import launcher
from arm_common.errors import EXIT_NODE_FAILED

STOPS = "import signal, sys, time; signal.signal(signal.SIGTERM, lambda *a: sys.exit(0)); time.sleep(60)"
# Deaf to SIGTERM, its stacks on SIGUSR1 as every node's (node_runtime.dump_stacks_on_request); the first
# announces its code as run_node does before the release, then hangs there.
DEAF = ("import faulthandler, signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); "
        "faulthandler.register(signal.SIGUSR1, all_threads=True); ")
HANGS_IN_RELEASE = DEAF + "from arm_common.errors import announce_exit_code; announce_exit_code(0); time.sleep(60)"
HANGS_BEFORE = DEAF + "time.sleep(60)"


def proc(tmp_path, name, code):
    log, exit_file = tmp_path / f"{name}.log", tmp_path / f"{name}.exit_code"
    env = {"PYTHONPATH": ":".join(sys.path), launcher.EXIT_CODE_FILE_VARIABLE: str(exit_file)}
    with open(log, "wb") as out:
        popen = subprocess.Popen([sys.executable, "-c", code], stdout=out, stderr=subprocess.STDOUT, env=env,
                                 start_new_session=True)
    return launcher.Proc(name, (name,), popen, log, exit_file=exit_file)


def stopped(tmp_path, monkeypatch, node_code):
    monkeypatch.setattr(launcher, "STOP_TIMEOUT_S", 1.5)
    sim, rec, node = (proc(tmp_path, "sim", STOPS), proc(tmp_path, "recorder", STOPS),
                      proc(tmp_path, "controller", node_code))
    time.sleep(1.0)   # every child past its imports, its SIGTERM handler set (the hanging one announced)
    code, message, _ = launcher._stop_in_order([rec, node, sim], sim, rec, 0, "run complete", [])
    return code, message, node


def test_a_hang_in_the_release_after_the_work_is_said_and_keeps_the_code(tmp_path, monkeypatch):
    code, message, node = stopped(tmp_path, monkeypatch, HANGS_IN_RELEASE)
    assert code == 0 and message.startswith("run complete"), message
    assert "node 'controller' hung releasing the middleware after its work was done (exit code 0)" in message
    assert node.popen.returncode == -9 and node.exit_code == 0


def test_a_hang_before_the_work_is_done_is_a_fault(tmp_path, monkeypatch):
    code, message, node = stopped(tmp_path, monkeypatch, HANGS_BEFORE)
    assert code == EXIT_NODE_FAILED
    assert "node 'controller' did not stop within 1.5 s of the stop signal" in message
    assert node.exit_code == -9
