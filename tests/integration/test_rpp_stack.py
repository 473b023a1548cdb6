"""rpp through the distributed stack: 5 processes over DDS, recorded to MCAP, read back from the file and compared
bit for bit with the offline twin (the joints are decoupled: each joint of the run is `simulate_step` of that joint)."""
import json

import numpy as np

from arm_recording.bag_reader import joint_state_arrays, read_bag
from arm_analysis.rpp.report import load_recording
from arm_analysis.rpp.experiment import simulate_step
from arm_control.rpp.lqr import PUBLISHED_GAINS
from arm_models.rpp.model import JOINT_NAMES

from conftest import arm

DURATION = 0.3
TS = 1e-3


def assert_equals_offline_twin(bag, controller):
    rec = load_recording(bag)
    assert len(rec.t) == round(DURATION / TS) + 1
    for k, joint in enumerate(JOINT_NAMES):
        t, y, u = simulate_step(joint, controller, DURATION, TS)
        assert np.allclose(rec.t, t, rtol=0, atol=1e-12)  # ns stamps / 1e9 against k·Ts
        assert np.array_equal(rec.y[:, k], y), joint
        assert np.array_equal(rec.u[:-1, k], u[:-1]), joint
        assert np.all(rec.r[:, k] == 10.0)
    return rec


def test_lqr_run_equals_the_offline_twin_and_reports_its_gains(bags):
    out = bags / "lqr"
    proc = arm("run", "rpp-step", "--set", "controller=lqr", "--set", f"duration={DURATION}", "--no-plots",
               "--out", str(out))
    assert_equals_offline_twin(out, "lqr")
    report = json.loads((out / "report.json").read_text())
    assert report["controller"] == "lqr" and report["model"] == "printed_state_space"
    assert report["gains"] == {j: list(PUBLISHED_GAINS[j]) for j in JOINT_NAMES}
    # A loaded machine may make the sim re-send a state (retransmits, answered from cache, then stale): the
    # equality with the twin above shows none was applied twice.
    assert report["steps"] == 300 and report["counts"]["rejected"] == 0
    assert report["counts"]["stale"] <= report["counts"]["retransmits"]
    for joint in JOINT_NAMES:
        assert {"overshoot_pct", "rise_s", "settling_s", "peak_effort"} <= set(report["step"][joint])
    assert "| joint1 |" in proc.stdout and "R = 10⁴" in proc.stdout
    # The printed models' extra states travel as joint1_aux / joint3_aux; each node ran as its own process.
    names = joint_state_arrays(read_bag(out, topics=["/joint_states"]), "/joint_states").names
    assert names == ["joint1", "joint2", "joint3", "joint1_aux", "joint3_aux"]
    assert {p.stem for p in (out / "run" / "logs").iterdir()} == {
        "recorder", "rpp_reference", "rpp_controller", "current_driver", "sim"}


def test_sweep_runs_the_three_controllers_each_equal_to_its_twin(bags):
    out = bags / "compare"
    arm("sweep", "rpp-compare", "--set", f"duration={DURATION}", "--no-plots", "--out", str(out))
    for controller in ("pid_parallel", "pid_interactive", "lqr"):
        assert_equals_offline_twin(out / controller, controller)
    summary = (out / "summary.md").read_text()
    assert "## The paper's claims beside the model" in summary and "Failed runs" not in summary
    assert all((out / f"compare_{j}.png").stat().st_size > 0 for j in JOINT_NAMES)


def test_bad_setting_stops_before_any_process_starts(bags):
    out = bags / "bad"
    proc = arm("run", "rpp-step", "--set", "controller=lqr", "--set", "model=transfer_function", "--out", str(out),
               check=False)
    assert proc.returncode == 2
    assert "'model'" in proc.stderr and "printed_state_space" in proc.stderr
    assert not out.exists()
