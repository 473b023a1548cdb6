"""One process of a run as the launcher keeps it, with real child processes: its label, its exit code (or the one
it announced), its signals to its process group, its usage and its log (arm_bringup.run_process)."""
import os
import signal
import subprocess
import time

import pytest

from arm_bringup import run_process
from arm_bringup.run_process import RunProcess, kill_all


def start(tmp_path, script, name="x", nodes=None):
    """A shell in a session of its own (as the launcher starts a process), its output in its log."""
    log = tmp_path / f"{name}.log"
    with open(log, "wb") as out:
        popen = subprocess.Popen(["sh", "-c", script], stdout=out, stderr=subprocess.STDOUT,
                                 start_new_session=True)
    return RunProcess(name, tuple(nodes or (name,)), popen, log)


def test_a_process_is_named_as_its_node_or_as_a_container_of_its_nodes(tmp_path):
    alone = start(tmp_path, "exit 0", "sim")
    group = start(tmp_path, "exit 0", "sim+current_driver", ("sim", "current_driver"))
    assert alone.label == "node 'sim'"
    assert group.label == "container 'sim+current_driver' (nodes sim, current_driver)"
    kill_all([alone, group])


def test_a_fresh_process_has_used_nothing_and_was_not_asked_to_stop(tmp_path):
    p = start(tmp_path, "exit 0")
    assert (p.peak_rss_kb, p.cpu_s, p.asked_to_stop, p.exit_file, p.announced) == (0, 0.0, False, None, None)
    p.popen.wait()


def test_the_exit_code_is_the_processs_unless_it_announced_one_before_it_was_killed(tmp_path):
    p = start(tmp_path, "exit 3")
    assert p.popen.wait() == 3 and p.exit_code == 3
    p.announced = 0
    assert p.exit_code == 0
    running = start(tmp_path, "sleep 30")
    assert running.exit_code is None
    running.kill()
    assert running.exit_code == -signal.SIGKILL


def test_stop_asks_the_whole_process_group_with_sigterm(tmp_path):
    # The shell's child inherits its group: the signal reaches it too, as it reaches a node's threads' process.
    p = start(tmp_path, "sleep 30 & echo $! ; wait")
    deadline = time.monotonic() + 10
    while not p.log.read_text().strip() and time.monotonic() < deadline:
        time.sleep(0.01)
    child = int(p.log.read_text())
    p.ask_to_stop()
    assert p.asked_to_stop and p.popen.wait() == -signal.SIGTERM
    deadline = time.monotonic() + 10
    while run_process_alive(child) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not run_process_alive(child)


def run_process_alive(pid: int) -> bool:
    try:
        state = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("code, asked, stopped", [(0, True, True), (130, True, True), (-signal.SIGTERM, True, True),
                                                  (0, False, False), (1, True, False), (-signal.SIGKILL, True, False)])
def test_stopped_as_asked_is_the_end_the_stop_signal_makes(tmp_path, code, asked, stopped):
    p = start(tmp_path, "exit 0")
    p.popen.wait()
    p.popen.returncode, p.asked_to_stop = code, asked
    assert p.stopped_as_asked() is stopped


def test_a_signal_to_a_process_that_has_ended_is_nothing(tmp_path):
    p = start(tmp_path, "exit 0")
    p.popen.wait()
    p.signal(signal.SIGKILL)
    p.kill()
    assert p.exit_code == 0


def test_a_signal_to_a_group_already_gone_is_quiet(tmp_path, monkeypatch):
    p = start(tmp_path, "sleep 30")

    def gone(pid, sig):
        raise ProcessLookupError
    monkeypatch.setattr(os, "killpg", gone)
    p.signal(signal.SIGTERM)
    monkeypatch.undo()
    p.kill()


def test_usage_is_sampled_while_it_lives_and_kept_after(tmp_path):
    p = start(tmp_path, "i=0; while [ $i -lt 200000 ]; do i=$((i+1)); done; sleep 30")
    time.sleep(0.3)
    p.sample_usage()
    assert p.peak_rss_kb > 100 and 0.0 < p.cpu_s < 30.0
    first = (p.peak_rss_kb, p.cpu_s)
    p.kill()
    p.sample_usage()     # gone: what was read stays
    assert (p.peak_rss_kb, p.cpu_s) == first


def test_the_cpu_time_counts_user_and_system_time():
    before = run_process.process_cpu_s(os.getpid())
    t_end = time.process_time() + 0.3
    while time.process_time() < t_end:
        pass
    after = run_process.process_cpu_s(os.getpid())
    assert 0.2 < after - before < 2.0
    assert after == pytest.approx(sum(os.times()[:2]), abs=0.05)


def test_the_peak_memory_is_the_kernels_vmhwm():
    status = open(f"/proc/{os.getpid()}/status").read()
    vmhwm = int(next(line for line in status.splitlines() if line.startswith("VmHWM:")).split()[1])
    assert run_process.peak_rss_kb(os.getpid()) == pytest.approx(vmhwm, rel=0.05)


def test_a_zombie_has_no_peak_memory(tmp_path):
    p = start(tmp_path, "exit 0")
    deadline = time.monotonic() + 10
    while "VmHWM" in open(f"/proc/{p.popen.pid}/status").read() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert run_process.peak_rss_kb(p.popen.pid) == 0
    p.popen.wait()


def test_the_tail_is_the_last_lines_of_its_log(tmp_path):
    p = start(tmp_path, "i=1; while [ $i -le 20 ]; do echo line $i; i=$((i+1)); done")
    p.popen.wait()
    assert p.tail() == "\n".join(f"line {i}" for i in range(6, 21))
    assert p.tail(2) == "line 19\nline 20"
    p.log.unlink()
    assert p.tail() == ""


def test_kill_all_kills_and_reaps_what_still_runs(tmp_path):
    done, running = start(tmp_path, "exit 4", "a"), start(tmp_path, "sleep 30", "b")
    done.popen.wait()
    kill_all([done, running])
    assert done.exit_code == 4 and running.popen.returncode == -signal.SIGKILL


def test_the_cpu_time_of_a_process_with_a_parenthesis_in_its_name(tmp_path):
    import shutil
    odd = tmp_path / "a) R b"          # /proc/<pid>/stat gives the name in parentheses: split at the last one
    odd.symlink_to(shutil.which("sleep"))
    child = subprocess.Popen([str(odd), "30"])
    try:
        time.sleep(0.1)
        assert 0.0 <= run_process.process_cpu_s(child.pid) < 5.0
    finally:
        child.kill()
        child.wait()


def test_a_log_that_is_not_utf8_is_still_read(tmp_path):
    p = start(tmp_path, "printf 'ok\\n\\377 bad\\n'")
    p.popen.wait()
    assert p.tail() == "ok\n\ufffd bad"
