"""A container forked from a warm `arm run` as the launcher sees it: the Popen surface it uses, and when it forks."""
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
    assert container_fork.available()
    release = threading.Event()
    other = threading.Thread(target=release.wait)
    other.start()
    try:
        assert not container_fork.available()   # a lock that thread holds would stay held in the child
    finally:
        release.set()
        other.join()


def test_every_registered_system_warms_in_the_run_server():
    from arm_bringup.warm_containers import warm
    assert warm() == []
