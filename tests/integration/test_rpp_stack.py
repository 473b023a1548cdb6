"""rpp through the distributed stack: 5 processes over DDS, recorded to MCAP, read back from the file and compared
bit for bit with the offline twin (the joints are decoupled: each joint of the run is `simulate_step` of that joint)."""
import json

import numpy as np

from arm_recording.bag_reader import joint_state_arrays, read_bag
from arm_rpp.report import load_recording
from arm_rpp.experiment import simulate_step
from arm_rpp.model import JOINT_NAMES

from stack_helpers import arm

DURATION = 0.3
TS = 1e-3


# Section 3.2's LQR gains as printed (u = −k x), written here and not imported from arm_rpp.lqr.
PAPER_GAINS = {
    "joint1": (-0.0100, -0.0001, -1.3334, -1.0329),
    "joint2": (-0.0141, -0.0368),
    "joint3": (-8.6145, -12.4583, -18.4413, -28.5162),
}
# The paper prints 4 decimals, so every gain the design reproduces lies within 5e-5 of it; joint 1's third
# entry is 3.1e-4 off (0.023 %) with the printed A[3, 2] = 1.667 (5/3 gives it to the digit). Achieved:
# largest |Δ| 4.2e-5 outside that entry (joint 2's k1, −0.014142), docs/testing.md.
GAIN_ATOL, GAIN_RTOL = 5e-5, 2.5e-4


def assert_equals_offline_twin(bag, controller, **options):
    rec = load_recording(bag)
    assert len(rec.t) == round(DURATION / TS) + 1
    for k, joint in enumerate(JOINT_NAMES):
        t, y, u = simulate_step(joint, controller, DURATION, TS, **options)
        assert np.allclose(rec.t, t, rtol=0, atol=1e-12)  # ns stamps / 1e9 against k·Ts
        assert np.array_equal(rec.y[:, k], y), joint
        assert np.array_equal(rec.u[:-1, k], u[:-1]), joint
        assert np.all(rec.r[:, k] == 10.0)
    return rec


def test_lqr_designed_by_the_stack_from_the_weights_gives_the_papers_gains(bags):
    """The controller node designs k with control.lqr from the weights (printed Q, R = 10⁴ for joints 1 and 2):
    the gains the run used, read from the MCAP's design record, against the paper's; the run equals its twin."""
    out = bags / "lqr"
    proc = arm("run", "rpp-step", "--set", "controller=lqr", "--set", "lqr_gains=reproducing_weights",
               "--set", f"duration={DURATION}", "--no-plots", "--out", str(out))
    assert_equals_offline_twin(out, "lqr", lqr_gains="reproducing_weights")
    report = json.loads((out / "report.json").read_text())
    assert report["controller"] == "lqr" and report["model"] == "printed_state_space"
    assert {j: d["gain_set"] for j, d in report["design"]["joints"].items()} == dict.fromkeys(JOINT_NAMES,
                                                                                             "reproducing_weights")
    for joint, paper in PAPER_GAINS.items():
        designed = np.array(report["gains"][joint])
        assert designed.shape == (len(paper),)
        assert np.allclose(designed, paper, rtol=GAIN_RTOL, atol=GAIN_ATOL), (joint, designed, paper)
        assert not np.array_equal(designed, paper)  # designed, not the printed constant passed through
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
