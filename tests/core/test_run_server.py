"""A sweep's run forked from the warm server: `arm <argv>` in a process of its own, its output in its log, its exit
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
    code, text = _run(["list"], tmp_path)
    assert code == 0
    assert "flex2-point" in text and "rrr" in text


def test_a_forked_run_exits_with_the_code_and_line_of_arm(tmp_path):
    code, text = _run(["run", "flex2-point", "--set", "Ts=-1", "--out", str(tmp_path / "bag")], tmp_path)
    assert code == 2
    assert "Ts" in text and "Traceback" not in text
    assert not (tmp_path / "bag").exists()


def test_a_forked_run_reads_the_environment_it_was_given_not_the_servers(tmp_path):
    # The server was started by an earlier test with this process's environment; this run's domain is its own.
    code, text = _run(["run", "flex2-point", "--out", str(tmp_path / "bag2")], tmp_path,
                      ARM_ROS_DOMAIN_ID="not-a-domain")
    assert code == 2 and "ARM_ROS_DOMAIN_ID" in text
