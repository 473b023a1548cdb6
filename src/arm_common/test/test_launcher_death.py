"""A process dies with the launcher that started it (arm_common.launcher_death), checked against the kernel
itself: real processes, a launcher killed with SIGKILL, and the orphan's end read by a subreaper that takes it
in (PR_SET_CHILD_SUBREAPER), as init would."""
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from arm_common import launcher_death
from arm_common.launcher_death import (LAUNCHER_VARIABLE, arm_in_child, arm_parent_death, die_with_launcher,
                                       end_after_grace, launcher_environment, launcher_pid)

# The subreaper: it starts a launcher, which starts the node and prints its pid; the launcher is then killed
# (SIGKILL) and the subreaper, the orphaned node's new parent, prints how the node ended and when.
REAPER = textwrap.dedent("""
    import ctypes, os, subprocess, sys, time
    ctypes.CDLL(None).prctl(36, 1)   # PR_SET_CHILD_SUBREAPER
    launcher = subprocess.Popen([sys.executable, "-c", sys.argv[1]], stdout=subprocess.PIPE, text=True)
    node = int(launcher.stdout.readline())
    time.sleep(float(sys.argv[2]))
    killed = time.monotonic()
    launcher.kill()
    launcher.wait()
    _, status = os.waitpid(node, 0)
    print(os.waitstatus_to_exitcode(status), time.monotonic() - killed)
""")
# The launcher: the node in its environment's name, the node's code given, its pid said.
LAUNCHER = textwrap.dedent("""
    import os, subprocess, sys, time
    env = {**os.environ, "ARM_LAUNCHER_PID": str(os.getpid())}
    node = subprocess.Popen([sys.executable, "-c", %r], env=env, preexec_fn=%s)
    print(node.pid, flush=True)
    time.sleep(60)
""")
NODE = textwrap.dedent("""
    import os, signal, sys, time
    from arm_common.launcher_death import die_with_launcher
    signal.signal(signal.SIGTERM, %s)
    print("gone" if die_with_launcher(grace_s=%r) else "tied", file=sys.stderr, flush=True)
    time.sleep(60)
""")


def orphan_end(node_code: str, preexec: str = "None", after_s: float = 0.5, cwd=None) -> tuple[int, float]:
    """(the node's exit code, seconds from the launcher's SIGKILL to the node's end)."""
    launcher = LAUNCHER % (node_code, preexec)
    if preexec != "None":
        launcher = "from arm_common.launcher_death import arm_in_child\n" + launcher
    out = subprocess.run([sys.executable, "-c", REAPER, launcher, str(after_s)], capture_output=True, text=True,
                         timeout=60, check=True)
    code, took = out.stdout.split()
    return int(code), float(took)


def test_the_grace_is_the_stated_four_seconds_within_the_five_of_the_bound():
    assert launcher_death.GRACE_S == 4.0


def test_a_kernel_without_pidfds_leaves_the_parent_death_signal_alone(monkeypatch):
    def no_pidfds(pid):
        raise OSError(38, "Function not implemented")
    monkeypatch.setattr(launcher_death, "_prctl", lambda *a: 0)   # not on the test process
    monkeypatch.setattr(launcher_death.os, "pidfd_open", no_pidfds)
    assert die_with_launcher({LAUNCHER_VARIABLE: str(os.getppid())}) is False   # tied to its parent
    assert die_with_launcher({LAUNCHER_VARIABLE: str(os.getpid())}) is True     # a launcher not its parent


def test_a_launcher_names_itself_or_the_pid_given_and_keeps_the_rest():
    env = launcher_environment({"A": "1"})
    assert env == {"A": "1", LAUNCHER_VARIABLE: str(os.getpid())}
    assert launcher_environment({}, pid=4242) == {LAUNCHER_VARIABLE: "4242"}


@pytest.mark.parametrize("value,pid", [("4242", 4242), ("2", 2), ("1", None), ("0", None), ("", None),
                                       ("-5", None), ("12a", None), (" 7", None)])
def test_the_launcher_is_a_pid_above_init_or_none(value, pid):
    assert launcher_pid({LAUNCHER_VARIABLE: value}) == pid


def test_no_launcher_named_is_a_process_started_by_hand():
    assert launcher_pid({}) is None
    assert die_with_launcher({}) is False


def test_the_parent_death_signal_is_asked_of_prctl():
    calls = []
    assert arm_parent_death(signal.SIGHUP, prctl=lambda *a: calls.append(a) or 0) is True
    assert calls == [(1, int(signal.SIGHUP))]
    assert arm_parent_death(prctl=lambda *a: calls.append(a) or -1) is False
    assert calls[-1] == (1, int(signal.SIGTERM))


def test_without_prctl_nothing_is_armed(monkeypatch):
    monkeypatch.setattr(launcher_death, "_prctl", None)
    assert arm_parent_death() is False


def test_the_kernel_keeps_the_signal_armed():
    # PR_GET_PDEATHSIG (2) reads back what was armed, in a child (the test process keeps its own).
    code = ("import ctypes, signal; from arm_common.launcher_death import arm_parent_death; "
            "assert arm_parent_death(signal.SIGUSR2); v = ctypes.c_int(); "
            "ctypes.CDLL(None).prctl(2, ctypes.byref(v)); print(v.value)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert int(out.stdout) == signal.SIGUSR2


def test_a_node_whose_launcher_is_killed_gets_sigterm_at_once():
    code, took = orphan_end(NODE % ("signal.SIG_DFL", 30.0))
    assert code == -signal.SIGTERM
    assert took < 5.0


def test_a_node_that_does_not_stop_on_sigterm_ends_itself_after_the_grace():
    code, took = orphan_end(NODE % ("signal.SIG_IGN", 0.5))
    assert code == 130
    assert 0.5 <= took < 5.0


def test_the_signal_armed_before_the_exec_reaches_a_process_that_never_armed_it():
    # The node sleeps without ever calling die_with_launcher: only the launcher's preexec_fn armed it.
    sleeper = "import time; time.sleep(60)"
    code, _ = orphan_end(sleeper, preexec="arm_in_child(os.getpid())")
    assert code == -signal.SIGTERM


def test_a_child_whose_parent_is_not_its_launcher_is_killed_before_the_exec():
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"],
                             preexec_fn=arm_in_child(os.getppid()))
    assert child.wait(30) == -signal.SIGKILL


def test_a_child_of_its_launcher_runs_on():
    child = subprocess.run([sys.executable, "-c", "print('ran')"], preexec_fn=arm_in_child(os.getpid()),
                           capture_output=True, text=True, timeout=30)
    assert child.returncode == 0 and child.stdout == "ran\n"


def test_a_launcher_already_gone_or_not_the_parent_is_said_so(monkeypatch):
    armed = []
    monkeypatch.setattr(launcher_death, "_prctl", lambda *a: armed.append(a) or 0)   # not on the test process
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    assert die_with_launcher({LAUNCHER_VARIABLE: str(dead.pid)}) is True
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        assert die_with_launcher({LAUNCHER_VARIABLE: str(other.pid)}) is True   # alive, but not our parent
    finally:
        other.kill()
        other.wait()
    assert armed == [(1, int(signal.SIGTERM))] * 2


def test_a_child_of_its_launcher_is_tied_to_it():
    node = subprocess.run([sys.executable, "-c", NODE.replace("time.sleep(60)", "") % ("signal.SIG_DFL", 1.0)],
                          env={**os.environ, LAUNCHER_VARIABLE: str(os.getpid())}, capture_output=True,
                          text=True, timeout=30)
    assert node.stderr.strip() == "tied"


def test_the_end_waits_for_the_watched_process_then_the_grace():
    watched = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"], stdin=subprocess.PIPE)
    ends = []
    thread = threading.Thread(target=end_after_grace, args=(os.pidfd_open(watched.pid), 0.3, ends.append))
    thread.start()
    time.sleep(0.3)
    assert ends == [] and thread.is_alive()
    closing = time.monotonic()   # it cannot end before its input closes; the grace starts after it ended
    watched.communicate(b"")
    thread.join(10)
    assert ends == [130]
    assert time.monotonic() - closing >= 0.3
