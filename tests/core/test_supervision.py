"""The launcher's supervision without ROS: process ends as events, the run's phase from the sim's log,
the time-outs, and how an end is described (arm_bringup.supervision, arm_bringup.composed.failed_node)."""
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

import pytest

from arm_bringup import supervision as sup
from arm_sim.supervisor import END_OF_RUN


@dataclass
class FakeProc:       # what ProcessWatch needs of the launcher's Proc: a Popen and a label
    popen: subprocess.Popen
    label: str = "node 'x'"


def test_describe_exit_names_the_signal_or_the_code():
    assert sup.describe_exit(-9) == "killed by SIGKILL"
    assert sup.describe_exit(-15) == "killed by SIGTERM"
    assert sup.describe_exit(1) == "exit code 1"


def test_process_watch_returns_a_process_the_moment_it_ends_and_only_once():
    quick = subprocess.Popen([sys.executable, "-c", "pass"])
    slow = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    watch = sup.ProcessWatch([FakeProc(quick), FakeProc(slow)])
    try:
        ended = []
        deadline = time.monotonic() + 30
        while not ended and time.monotonic() < deadline:
            ended = watch.wait(1.0)
        assert [p.popen for p in ended] == [quick] and quick.returncode == 0
        slow.send_signal(signal.SIGKILL)
        ended = watch.wait(30.0)      # woken by the pidfd, not by the time-out
        assert [p.popen for p in ended] == [slow] and slow.returncode == -9
        assert watch.wait(0.0) == []
    finally:
        watch.close()
        for p in (quick, slow):
            if p.poll() is None:
                p.kill()
                p.wait()


def test_a_stopped_process_is_named_by_its_state():
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        assert sup.stopped_processes([FakeProc(child)]) == []
        child.send_signal(signal.SIGSTOP)
        deadline = time.monotonic() + 10
        while sup.process_state(child.pid) != "T" and time.monotonic() < deadline:
            time.sleep(0.01)
        assert sup.stopped_processes([FakeProc(child)]) == ["node 'x' is stopped (process state T: SIGSTOP)"]
    finally:
        child.kill()
        child.wait()
    assert sup.process_state(child.pid) == ""


def test_sim_log_gives_the_phase_the_step_and_the_sims_reason(tmp_path):
    log = tmp_path / "sim.log"
    log.write_text("[INFO] [1.0] [sim]: starting\n")
    sim_log = sup.SimLog(log, now=0.0)
    assert sim_log.read(1.0) == sup.START_UP and sim_log.where() == "start-up (before step 0)"
    with open(log, "a") as f:
        f.write("progress 0/2000\nprogress 4")          # a line still being written is not read yet
    assert sim_log.read(2.0) == sup.STEPPING and sim_log.step == 0 and sim_log.last_progress == 2.0
    with open(log, "a") as f:
        f.write("0/2000\n[ERROR] [3.5] [sim]: lqr_pid stopped answering; steps=40, exit_code=4\n"
                f"{END_OF_RUN} 4\n")
    assert sim_log.read(3.0) == sup.SHUTDOWN and sim_log.step == 40
    assert sim_log.end_reason() == "lqr_pid stopped answering"


def test_hang_time_outs_per_phase(tmp_path):
    sim_log = sup.SimLog(tmp_path / "absent.log", now=0.0)
    bound = 15.0 + sup.HANG_MARGIN_S
    assert sup.hang_message(sim_log, bound - 0.1, 0.0, 15.0) is None
    assert f"did not start stepping within {bound:.0f} s" in sup.hang_message(sim_log, bound + 0.1, 0.0, 15.0)
    sim_log.phase, sim_log.last_progress, sim_log.step = sup.STEPPING, 100.0, 7
    assert sup.hang_message(sim_log, 100.0 + sup.HEARTBEAT_TIMEOUT_S - 0.1, 0.0, 15.0) is None
    assert "no progress for 10 s near step 7" in sup.hang_message(sim_log, 100.0 + sup.HEARTBEAT_TIMEOUT_S + 0.1,
                                                                  0.0, 15.0)
    sim_log.phase, sim_log.ended_at = sup.SHUTDOWN, 200.0     # its end of run read at 200 s: it exits by itself
    assert sup.hang_message(sim_log, 200.0 + sup.STOP_TIMEOUT_S - 0.1, 0.0, 15.0) is None
    assert "did not exit within 10 s of its end of run" in sup.hang_message(
        sim_log, 200.0 + sup.STOP_TIMEOUT_S + 0.1, 0.0, 15.0)   # stopped (SIGSTOP) before it could


def test_the_end_of_run_is_timed_on_the_readers_clock(tmp_path):
    log = tmp_path / "sim.log"
    log.write_text(f"progress 0/10\n{END_OF_RUN} 0\n")
    sim_log = sup.SimLog(log, now=0.0)
    assert sim_log.read(42.0) == sup.SHUTDOWN and sim_log.ended_at == 42.0


def test_a_composed_callbacks_exception_is_pinned_on_its_node():
    pytest.importorskip("rclpy")
    from arm_bringup.composed import failed_node

    class Law:
        def step(self):
            raise ZeroDivisionError("gain")

    class Node:
        def __init__(self):
            self.law = Law()

        def on_state(self):
            self.law.step()       # the innermost frame is the law's; the node's is the one named

    nodes = {"sim": Node(), "lqr_pid": Node()}
    try:
        nodes["lqr_pid"].on_state()
    except ZeroDivisionError as err:
        assert failed_node(err, nodes) == "lqr_pid"
