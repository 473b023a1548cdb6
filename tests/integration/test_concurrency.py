"""Concurrency: four runs at once on two cores equal the same runs one at a time, bit for bit; a second `arm run`
into the --out of a running one is refused in one line and leaves the running one unharmed."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from arm_flex2.analysis import load_recording
from arm_common import strict_json, system
from arm_common.scenarios import load
from arm_common.system import simulate
from stack_helpers import REPO, arm, recorded_joint_states, twin_joint_states, validate_bag
from injector import wait_until

# Four short composed runs (the nominal plant and three drawn ones, under pd): --samples 3 makes 4 runs.
STUDY = ("flex2-robustness", "--samples", "3", "--seed", "11", "--set", "controllers=pd", "--set", "duration=0.3",
         "--no-plots")
RUNS = ("nominal_pd", "s001_pd", "s002_pd", "s003_pd")
# What a run's wall clock decides, and the sweep's own bookkeeping: everything else must be equal.
WALL_CLOCK = {"wall_s", "steps_per_s", "sweep_run", "timing", "resources"}
SAME = ("errors", "currents", "whole_run", "steps", "samples", "settings")


def _report(results, name) -> dict:
    return json.loads((results / name / "report.json").read_text())


def _without_wall_clock(report: dict) -> dict:
    return {k: v for k, v in report.items() if k not in WALL_CLOCK}


@pytest.fixture(scope="module")
def four_at_once(tmp_path_factory):
    out = tmp_path_factory.mktemp("jobs4")
    proc = arm("sweep", *STUDY, "--jobs", "4", "--out", str(out))
    assert "4 runs, 4 at a time" in proc.stderr and "4/4 done, 0 failed" in proc.stderr, proc.stderr
    return out


def test_four_runs_at_once_on_two_cores_each_equal_their_twin(four_at_once):
    """CI's part: the four ran at once (every run's span overlaps every other's), and each recording is its
    numpy twin's, bit for bit, as a run alone is (the twin is the same loop without middleware)."""
    spans = [json.loads((four_at_once / name / "sweep_run.json").read_text()) for name in RUNS]
    assert max(s["started_at"] for s in spans) < min(s["ended_at"] for s in spans)
    for name in RUNS:
        settings = strict_json.loads((four_at_once / name / "run" / "run_info.json").read_text())["settings"]
        _, stamps, position, velocity = twin_joint_states("flex2", system.resolve("flex2", settings))
        validate_bag(four_at_once / name)
        recorded = recorded_joint_states(four_at_once / name)
        assert np.array_equal(recorded.stamps_ns, stamps), name
        assert np.array_equal(recorded.position, position) and np.array_equal(recorded.velocity, velocity), name


@pytest.mark.slow
def test_four_runs_at_once_give_the_reports_of_the_same_runs_one_at_a_time(four_at_once, tmp_path):
    alone = tmp_path / "jobs1"
    one = arm("sweep", *STUDY, "--jobs", "1", "--out", str(alone))
    assert "4 runs, 1 at a time" in one.stderr and "4/4 done, 0 failed" in one.stderr, one.stderr
    for name in RUNS:
        a, b = _report(four_at_once, name), _report(alone, name)
        assert set(SAME) <= set(a) and _without_wall_clock(a) == _without_wall_clock(b), name
        x, y = recorded_joint_states(four_at_once / name), recorded_joint_states(alone / name)
        assert np.array_equal(x.stamps_ns, y.stamps_ns) and np.array_equal(x.position, y.position), name
        assert np.array_equal(x.velocity, y.velocity) and np.array_equal(x.effort, y.effort), name
    assert (json.loads((four_at_once / "robustness.json").read_text())
            == json.loads((alone / "robustness.json").read_text()))


def test_a_second_run_into_the_out_of_a_running_one_is_refused_in_one_line(tmp_path):
    out = tmp_path / "first"
    first = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--no-plots", "--out",
                              str(out), "--set", "controller=pd", "--set", "duration=2"],
                             cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env={k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"})
    work = tmp_path / ".first.run"
    wait_until(lambda: (work / "pids.json").exists() and any(out.glob("*.mcap")), timeout=300,
               what="the first run's recording")
    second = arm("run", "flex2-point", "--no-plots", "--out", str(out), "--set", "duration=0.1", check=False)
    assert second.returncode == 2, second.stderr
    lines = [line for line in second.stderr.splitlines() if line.strip()]
    assert lines == [f"arm run: error: {out} exists already: choose another --out"], second.stderr
    assert "Traceback" not in second.stdout + second.stderr
    _, stderr = first.communicate(timeout=300)
    assert first.returncode == 0, stderr
    twin = simulate("flex2", load("flex2-point").with_overrides({"controller": "pd", "duration": 2}).settings)
    assert np.array_equal(load_recording(out).x, twin.x)     # the running one is whole: the twin, bit for bit
