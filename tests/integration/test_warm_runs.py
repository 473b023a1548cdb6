"""A sweep's run forked from the warm run server starts its container as a fork of itself, warm
(arm_bringup.container_fork), and records what a container started as a new interpreter records."""
import os

import numpy as np

from arm_bringup import container_fork, run_server

from stack_helpers import arm, recorded_joint_states

SHORT = ["--set", "layout=composed", "--set", "controller=pd_ff", "--set", "duration=0.3", "--no-plots"]


def test_a_run_server_run_forks_its_container_and_records_what_a_cold_one_records(tmp_path):
    cold, warm = tmp_path / "cold", tmp_path / "warm"
    arm("run", "flex2-point", *SHORT, "--out", str(cold))
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}   # the run leases its own
    process = run_server.start(["flex2-point", *SHORT, "--out", str(warm)], tmp_path / "warm.log", env)
    process.join(180)
    assert process.exitcode == 0, (tmp_path / "warm.log").read_text()

    def first_line(bag):
        return (bag / "run" / "logs" / "composed.log").read_text().splitlines()[0]
    assert first_line(warm).startswith(container_fork.FORKED)
    assert not first_line(cold).startswith(container_fork.FORKED)   # `arm run` itself starts it as a new process
    cold_states, warm_states = recorded_joint_states(cold), recorded_joint_states(warm)
    assert len(cold_states.stamps_s) == 301 and cold_states.names == warm_states.names
    for field in ("stamps_s", "position", "velocity", "effort"):
        assert np.array_equal(getattr(cold_states, field), getattr(warm_states, field)), field
