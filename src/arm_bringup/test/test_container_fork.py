"""A container forked from a warm `arm run` (arm_bringup.container_fork): the Popen surface the launcher uses, when
it forks, and the child it makes: a session of its own, its log, the run's environment, its exit code."""
import os
import signal
import threading
import time

import pytest

from arm_bringup import container_fork
from arm_bringup.container_fork import ForkedContainer


def _child(then):
    pid = os.fork()
    if pid == 0:
        try:
            then()
        finally:
            os._exit(99)
    return ForkedContainer(pid)


def test_its_exit_code_is_the_childs_and_poll_keeps_it_once_reaped():
    process = _child(lambda: os._exit(3))
    assert process.wait() == 3
    assert process.poll() == 3 and process.returncode == 3


def test_a_signal_that_ends_it_is_a_negative_code_as_popen_gives():
    process = _child(lambda: time.sleep(30))
    assert process.poll() is None
    os.kill(process.pid, signal.SIGTERM)
    assert process.wait() == -signal.SIGTERM


def test_only_an_enabled_single_threaded_launcher_forks(monkeypatch):
    monkeypatch.setattr(container_fork, "_enabled", False)
    assert not container_fork.available()
    monkeypatch.setattr(container_fork, "_enabled", True)
    with monkeypatch.context() as alone:   # as a launcher is (earlier tests here may have left threads behind)
        alone.setattr(container_fork.threading, "active_count", lambda: 1)
        assert container_fork.available()
    release = threading.Event()
    other = threading.Thread(target=release.wait)
    other.start()
    try:
        assert not container_fork.available()   # a lock that thread holds would stay held in the child
    finally:
        release.set()
        other.join()


@pytest.fixture
def fake_container(monkeypatch):
    """`composed.main` replaced by `behaviour` in this process, so that a forked child runs it instead."""
    composed = pytest.importorskip("arm_bringup.composed")

    def use(behaviour):
        monkeypatch.setattr(composed, "main", behaviour)
    return use


def test_a_forked_container_runs_composed_in_a_session_of_its_own_with_the_runs_environment(tmp_path,
                                                                                            fake_container):
    def main(argv):
        import sys
        print(f"argv {argv}; sid {os.getsid(0) == os.getpid()}; env {sorted(os.environ)}; "
              f"stdin {os.read(0, 10)!r}")
        print("to stderr", file=sys.stderr)
        sys.exit(3)
    fake_container(main)
    log = tmp_path / "composed.log"
    log.write_text("an older run's lines\n")
    process = container_fork.start(tmp_path / "nodes.json", log, {"ARM_ONLY": "1"})
    assert process.wait() == 3
    lines = log.read_text().splitlines()
    assert lines[0] == f"{container_fork.FORKED} {os.getpid()}"
    assert lines[1] == f"argv ['--manifest', '{tmp_path / 'nodes.json'}']; sid True; env ['ARM_ONLY']; stdin b''"
    assert lines[2:] == ["to stderr"]


def test_a_container_that_raises_is_a_failed_node_with_its_traceback_in_its_log(tmp_path, fake_container):
    def main(argv):
        raise RuntimeError("a broken node")
    fake_container(main)
    process = container_fork.start(tmp_path / "m.json", tmp_path / "c.log", {})
    assert process.wait() == 4
    text = (tmp_path / "c.log").read_text()
    assert "Traceback" in text and text.rstrip().endswith("RuntimeError: a broken node")


def test_an_exit_without_an_integer_code_is_a_failed_node(tmp_path, fake_container):
    import sys
    fake_container(lambda argv: sys.exit("done"))
    assert container_fork.start(tmp_path / "m.json", tmp_path / "c.log", {}).wait() == 4
    fake_container(lambda argv: sys.exit(0))
    assert container_fork.start(tmp_path / "m.json", tmp_path / "c.log", {}).wait() == 0


def test_a_detached_process_appends_to_its_log_when_asked_and_takes_the_default_signal_handlers(tmp_path):
    log = tmp_path / "run.log"
    log.write_text("kept\n")
    pid = os.fork()
    if pid == 0:
        try:
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            container_fork.detach(log, {"A": "1"}, append=True)
            print(f"{os.environ.get('A')} {signal.getsignal(signal.SIGTERM) == signal.SIG_DFL} "
                  f"{signal.getsignal(signal.SIGINT) is signal.default_int_handler}")
        finally:
            os._exit(0)
    os.waitpid(pid, 0)
    assert log.read_text() == "kept\n1 True True\n"
