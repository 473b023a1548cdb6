"""A sweep's run forked from the warm server: `arm run <argv>` in a process of its own, its output in its log, its exit
code and its environment its own (arm_bringup.run_server)."""
from __future__ import annotations

import os

from arm_bringup import run_server


def _run(argv, tmp_path, **env_changes):
    log = tmp_path / "run.log"
    env = {**os.environ, **env_changes}
    process = run_server.start(argv, log, env)
    process.join(120)
    assert process.exitcode is not None, "the forked run did not end"
    return process.exitcode, log.read_text()


def test_a_forked_run_writes_what_arm_says_into_its_log(tmp_path):
    code, text = _run(["--help"], tmp_path)
    assert code == 0
    assert "usage: arm run" in text and "--set KEY=VALUE" in text


def test_a_forked_run_exits_with_the_code_and_line_of_arm(tmp_path):
    code, text = _run(["flex2-point", "--set", "Ts=-1", "--out", str(tmp_path / "bag")], tmp_path)
    assert code == 2
    assert "Ts" in text and "Traceback" not in text
    assert not (tmp_path / "bag").exists()


def test_a_forked_run_reads_the_environment_it_was_given_not_the_servers(tmp_path):
    # The server was started by an earlier test with this process's environment; this run's domain is its own.
    code, text = _run(["flex2-point", "--out", str(tmp_path / "bag2")], tmp_path,
                      ARM_ROS_DOMAIN_ID="not-a-domain")
    assert code == 2 and "ARM_ROS_DOMAIN_ID" in text


def test_a_daemonic_worker_starts_its_run_cold_as_a_new_interpreter(tmp_path, monkeypatch):
    import types
    monkeypatch.setattr(run_server.multiprocessing, "current_process", lambda: types.SimpleNamespace(daemon=True))
    log = tmp_path / "run.log"
    log.write_text("before\n")
    process = run_server.start(["--help"], log, {**os.environ, "ARM_SWEEP_PARENT": str(os.getpid())})
    assert isinstance(process, run_server._Cold) and process.pid > 0
    process.join(120)
    assert process.exitcode == 0
    text = log.read_text()
    assert text.startswith("before\n") and "usage: arm run" in text     # appended: the attempt's log goes on


def test_a_cold_runs_wait_returns_at_its_time_out():
    import subprocess
    import sys
    import time
    cold = run_server._Cold(subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"]))
    t0 = time.monotonic()
    cold.join(0.2)
    assert cold.exitcode is None and 0.15 < time.monotonic() - t0 < 10
    cold._popen.kill()
    cold.join()
    assert cold.exitcode == -9


def test_the_forkserver_is_made_once_and_preloads_the_command_line():
    first = run_server._forkserver()
    assert run_server._forkserver() is first
    assert "arm_bringup.run_command" in run_server.PRELOAD and "arm_bringup.warm_containers" in run_server.PRELOAD
