"""The launcher's watch over a run without ROS: process ends as events, the run's phase from the sim's log, the
time-outs, what an end means for the run, and the watch itself over real processes (arm_bringup.process_watch)."""
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

import types

import pytest

from arm_bringup import process_watch as sup
from arm_bringup.run_process import RunProcess, kill_all
from arm_sim.supervisor import END_OF_RUN


@dataclass
class FakeProc:       # what ProcessWatch needs of the launcher's Proc: a Popen and a label
    popen: subprocess.Popen
    label: str = "node 'x'"


def test_describe_exit_names_the_signal_or_the_code():
    assert sup.describe_exit(-9) == "killed by SIGKILL"
    assert sup.describe_exit(-15) == "killed by SIGTERM"
    assert sup.describe_exit(1) == "exit code 1"
    assert sup.describe_exit(0) == "exit code 0"
    assert sup.describe_exit(-99) == "killed by signal 99"     # no signal of that number


def test_the_phases_are_named_as_the_fault_matrix_names_them_and_the_bounds_are_the_documented_ones():
    assert (sup.START_UP, sup.STEPPING, sup.SHUTDOWN) == ("start-up", "stepping", "shutdown")
    assert (sup.HANG_MARGIN_S, sup.HEARTBEAT_TIMEOUT_S, sup.STOP_TIMEOUT_S) == (30.0, 10.0, 10.0)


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
        t0 = time.monotonic()
        assert watch.wait(0.3) == [] and time.monotonic() - t0 >= 0.25   # the time-out is in seconds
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


@pytest.mark.parametrize("state, stopped", [("T", True), ("t", True), ("S", False), ("R", False), ("", False)])
def test_a_process_stopped_or_traced_counts_as_stopped(monkeypatch, state, stopped):
    monkeypatch.setattr(sup, "process_state", lambda pid: state)
    assert sup.is_stopped(1) is stopped


def test_sim_log_gives_the_phase_the_step_and_the_sims_reason(tmp_path):
    log = tmp_path / "sim.log"
    log.write_text("[INFO] [1.0] [sim]: starting\n")
    sim_log = sup.SimLog(log, now=0.0)
    assert (sim_log.phase, sim_log.step, sim_log.steps, sim_log.quiet_since, sim_log.reason,
            sim_log.end_seen_at) == (sup.START_UP, 0, 0, 0.0, "", None)
    assert sim_log.read(1.0) == sup.START_UP and sim_log.where() == "start-up (before step 0)"
    assert sim_log.end_reason() == "" and sim_log.quiet_since == 0.0
    with open(log, "a") as f:
        f.write("progress 0/2000\nprogress 4")          # a line still being written is not read yet
    assert sim_log.read(2.0) == sup.STEPPING and sim_log.step == 0 and sim_log.quiet_since == 2.0
    assert sim_log.where() == "stepping (near step 0 of 2000)"
    with open(log, "a") as f:
        f.write("0/2000\n[ERROR] [3.5] [sim]: lqr_pid stopped answering; steps=40, exit_code=4\n"
                f"{END_OF_RUN} 4\n")
    before = time.time()
    assert sim_log.read(3.0) == sup.SHUTDOWN and sim_log.step == 40 and sim_log.steps == 2000
    assert sim_log.end_reason() == "lqr_pid stopped answering"
    assert sim_log.where() == "shutdown (after the last step)"
    assert before <= sim_log.end_seen_at <= time.time() and sim_log.quiet_since == 3.0
    with open(log, "a") as f:
        f.write("progress 2000/2000\n")               # a late progress line does not restart the shutdown's clock
    assert sim_log.read(4.0) == sup.SHUTDOWN and sim_log.step == 2000 and sim_log.quiet_since == 3.0


def test_sim_log_reads_its_first_line_whole_and_each_line_once(tmp_path):
    log = tmp_path / "sim.log"
    log.write_bytes(b"progress 1/9\n")
    sim_log = sup.SimLog(log, now=0.0)
    assert sim_log.read(1.0) == sup.STEPPING and (sim_log.step, sim_log.steps) == (1, 9)
    with open(log, "ab") as f:
        f.write(b"progress 2/9\n\xff not utf-8\n")
    sim_log.read(2.0)
    assert sim_log.step == 2
    sim_log.step = 0
    assert sim_log.read(3.0) == sup.STEPPING and sim_log.step == 0 and sim_log.quiet_since == 2.0   # nothing new
    assert sup.SimLog(tmp_path / "absent.log", 0.0).read(1.0) == sup.START_UP


def test_hang_time_outs_per_phase(tmp_path):
    sim_log = sup.SimLog(tmp_path / "absent.log", now=5.0)
    bound = 15.0 + sup.HANG_MARGIN_S
    assert sup.hang_message(sim_log, 5.0 + bound, 15.0) is None
    assert sup.hang_message(sim_log, 5.0 + bound + 0.1, 15.0) == (
        "the sim did not start stepping within 45 s (its start_timeout_s 15 s + 30 s): it stopped answering")
    sim_log.phase, sim_log.quiet_since, sim_log.step = sup.STEPPING, 100.0, 7
    assert sup.hang_message(sim_log, 100.0 + sup.HEARTBEAT_TIMEOUT_S, 15.0) is None
    assert sup.hang_message(sim_log, 100.0 + sup.HEARTBEAT_TIMEOUT_S + 0.1, 15.0) == (
        "the sim printed no progress for 10 s near step 7: it stopped answering")
    sim_log.phase, sim_log.quiet_since = sup.SHUTDOWN, 200.0     # its end of run read at 200 s: it exits by itself
    assert sup.hang_message(sim_log, 200.0 + sup.STOP_TIMEOUT_S, 15.0) is None
    assert sup.hang_message(sim_log, 200.0 + sup.STOP_TIMEOUT_S + 0.1, 15.0) == (
        "the sim completed every step but did not exit within 10 s of its end of run: it stopped answering")


def test_the_end_of_run_is_timed_on_the_readers_clock(tmp_path):
    log = tmp_path / "sim.log"
    log.write_text(f"progress 0/10\n{END_OF_RUN} 0\n")
    sim_log = sup.SimLog(log, now=0.0)
    assert sim_log.read(42.0) == sup.SHUTDOWN and sim_log.quiet_since == 42.0


def test_a_process_is_in_the_state_the_kernel_gives_even_with_a_parenthesis_in_its_name(tmp_path):
    odd = tmp_path / "a) R b"            # /proc/<pid>/stat has the name in parentheses: split at the last one
    odd.symlink_to(shutil.which("sleep"))
    child = subprocess.Popen([str(odd), "30"])
    try:
        deadline = time.monotonic() + 10
        while sup.process_state(child.pid) != "S" and time.monotonic() < deadline:
            time.sleep(0.01)
        assert sup.process_state(child.pid) == "S" and not sup.is_stopped(child.pid)
    finally:
        child.kill()
        child.wait()


def test_quoted_log_lines_are_indented_and_an_empty_log_says_so():
    assert sup.indent("a\nb") == "  | a\n  | b"
    assert sup.indent("") == "  | (empty)"


# --- what an end means, and the watch over real processes ------------------------------------------------------

def ended(tmp_path, name, code, nodes=None, log_text=""):
    """A process of the run that has ended with `code` (its log holding `log_text`)."""
    log = tmp_path / f"{name}.log"
    log.write_text(log_text)
    return RunProcess(name, tuple(nodes or (name,)), types.SimpleNamespace(returncode=code, pid=0), log)


@pytest.fixture
def run(tmp_path):
    """A distributed run's sim, recorder and controller as ended processes, and the sim's log read in a phase."""
    def make(phase=sup.START_UP, sim_code=0, rec_code=0, ctl_code=0, sim_nodes=None):
        sim = ended(tmp_path, "sim", sim_code, sim_nodes, "[ERROR] [3.5] [sim]: lqr_pid stopped; steps=4\n")
        rec, ctl = ended(tmp_path, "recorder", rec_code), ended(tmp_path, "lqr_pid", ctl_code, log_text="boom\n")
        sim_log = sup.SimLog(tmp_path / "none.log", 0.0)
        sim_log.phase = phase
        return sim, rec, ctl, sim_log
    return make


def test_a_process_that_rejects_its_parameters_is_bad_input(run):
    sim, rec, ctl, sim_log = run(ctl_code=2)
    assert sup.end_verdict(ctl, sim, rec, sim_log) == (2, "node 'lqr_pid' rejected its parameters:\nboom")


def test_an_end_quotes_the_last_five_lines_of_its_log(run):
    sim, rec, ctl, sim_log = run(ctl_code=2, sim_code=4)
    lines = [f"line {i}" for i in range(1, 9)]
    for p in (ctl, sim):
        p.log.write_text("\n".join(lines) + "\n")
    assert sup.end_verdict(ctl, sim, rec, sim_log)[1] == "node 'lqr_pid' rejected its parameters:\n" + "\n".join(
        lines[-5:])
    quoted = "\n".join(f"  | {line}" for line in lines[-5:])
    assert sup.end_verdict(sim, sim, rec, sim_log)[1].endswith(f"its log {sim.log}:\n{quoted}")
    ctl.popen.returncode = 1
    assert sup.end_verdict(ctl, sim, rec, sim_log)[1].endswith(f"its log {ctl.log}:\n{quoted}")


def test_the_sims_end_is_the_runs_with_its_own_reason(run, tmp_path):
    sim, rec, _, sim_log = run()
    assert sup.end_verdict(sim, sim, rec, sim_log) == (0, "run complete")
    for code in (3, 4):
        sim, rec, _, sim_log = run(sim_code=code)
        sim_log.reason = "diverged at t = 1.5 s"
        assert sup.end_verdict(sim, sim, rec, sim_log) == (
            code, f"sim ended the run with exit code {code}: diverged at t = 1.5 s")
    sim, rec, _, sim_log = run(sim_code=4, sim_nodes=("sim", "current_driver"))   # no reason read: its log
    assert sup.end_verdict(sim, sim, rec, sim_log) == (
        4, f"sim (in container 'sim' (nodes sim, current_driver)) ended the run with exit code 4: the last lines "
           f"of its log {sim.log}:\n  | [ERROR] [3.5] [sim]: lqr_pid stopped; steps=4")


def test_any_other_end_before_the_runs_is_a_failed_node_or_a_recording_fault(run):
    sim, rec, ctl, sim_log = run(ctl_code=-9, rec_code=1)
    assert sup.end_verdict(ctl, sim, rec, sim_log) == (
        4, f"node 'lqr_pid' ended during start-up (before step 0): killed by SIGKILL; the last lines of its log "
           f"{ctl.log}:\n  | boom")
    assert sup.end_verdict(rec, sim, rec, sim_log)[0] == 5
    sim, rec, ctl, sim_log = run(sim_code=1)
    assert sup.end_verdict(sim, sim, rec, sim_log)[1].startswith("node 'sim' ended during start-up (before step 0): "
                                                                 "exit code 1; ")


def test_a_recorder_that_closes_after_the_sims_end_is_no_verdict_but_one_before_it_is(run):
    sim, rec, _, sim_log = run(phase=sup.SHUTDOWN)
    assert sup.end_verdict(rec, sim, rec, sim_log) is None
    sim, rec, _, sim_log = run(phase=sup.STEPPING)
    assert sup.end_verdict(rec, sim, rec, sim_log)[0] == 5
    sim, rec, ctl, sim_log = run(phase=sup.SHUTDOWN)
    assert sup.end_verdict(ctl, sim, rec, sim_log)[0] == 4   # only the recorder may end by itself then


def start(tmp_path, name, script, nodes=None):
    log = tmp_path / f"{name}.log"
    with open(log, "wb") as out:
        popen = subprocess.Popen(["sh", "-c", script], stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    return RunProcess(name, tuple(nodes or (name,)), popen, log)


STEPS = "echo progress 0/3; sleep 0.2; echo progress 3/3; echo '{end} 0'; sleep 0.1".format(end=END_OF_RUN)


@pytest.fixture
def procs():
    started = []
    yield started
    kill_all(started)


def test_the_watch_ends_with_the_sim_and_reports_progress_and_usage(tmp_path, procs):
    sim = start(tmp_path, "sim", STEPS + "; exit 0")
    rec = start(tmp_path, "recorder", "sleep 30")
    procs += [rec, sim]
    seen = []
    code, message, sim_log = sup.watch_run(procs, sim, rec, [], seen.append, 15.0)
    assert (code, message) == (0, "run complete")
    assert (sim_log.phase, sim_log.step, sim_log.steps) == (sup.SHUTDOWN, 3, 3)
    assert seen and set(seen) == {sim.log}
    assert rec.peak_rss_kb > 0 and rec.popen.returncode is None


def test_a_signal_to_the_launcher_ends_the_watch(tmp_path, procs):
    sim, rec = start(tmp_path, "sim", "sleep 30"), start(tmp_path, "recorder", "sleep 30")
    procs += [rec, sim]
    code, message, _ = sup.watch_run(procs, sim, rec, [signal.SIGTERM], None, 15.0)
    assert (code, message) == (130, "interrupted by SIGTERM")


def test_a_node_that_dies_ends_the_watch_naming_a_stopped_neighbour(tmp_path, procs):
    sim, rec = start(tmp_path, "sim", "echo progress 0/9; sleep 30"), start(tmp_path, "recorder", "sleep 30")
    ctl = start(tmp_path, "lqr_pid", "sleep 0.5; echo dying; exit 7")
    procs += [rec, ctl, sim]
    rec.popen.send_signal(signal.SIGSTOP)
    code, message, sim_log = sup.watch_run(procs, sim, rec, [], None, 15.0)
    assert code == 4 and sim_log.phase == sup.STEPPING
    assert message == (f"node 'lqr_pid' ended during stepping (near step 0 of 9): exit code 7; the last lines of "
                       f"its log {ctl.log}:\n  | dying\nnode 'recorder' is stopped (process state T: SIGSTOP)")


def test_a_recorder_closing_in_shutdown_does_not_end_the_watch_before_the_sim(tmp_path, procs):
    sim = start(tmp_path, "sim", f"echo progress 0/1; echo '{END_OF_RUN} 0'; sleep 0.8; exit 3")
    rec = start(tmp_path, "recorder", "sleep 0.4; exit 0")
    procs += [rec, sim]
    code, message, _ = sup.watch_run(procs, sim, rec, [], None, 15.0)
    assert code == 3 and message.startswith("sim ended the run with exit code 3: ")


def test_a_sim_that_never_starts_stepping_is_found_hung(tmp_path, procs, monkeypatch):
    monkeypatch.setattr(sup, "HANG_MARGIN_S", 0.4)
    sim, rec = start(tmp_path, "sim", "sleep 30"), start(tmp_path, "recorder", "sleep 30")
    procs += [rec, sim]
    t0 = time.monotonic()
    code, message, _ = sup.watch_run(procs, sim, rec, [], None, 0.2)
    assert 0.6 <= time.monotonic() - t0 < 5.0
    assert (code, message) == (4, "the sim did not start stepping within 1 s (its start_timeout_s 0.2 s + 0.4 s): "
                                  "it stopped answering")
    rec.popen.send_signal(signal.SIGSTOP)                      # a stopped neighbour is named with the hang
    deadline = time.monotonic() + 10
    while not sup.is_stopped(rec.popen.pid) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert sup.watch_run(procs, sim, rec, [], None, 0.2)[1] == (
        "the sim did not start stepping within 1 s (its start_timeout_s 0.2 s + 0.4 s): it stopped answering\n"
        "node 'recorder' is stopped (process state T: SIGSTOP)")
