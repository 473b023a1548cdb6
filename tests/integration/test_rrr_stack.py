"""rrr through the distributed stack: case 1a (published mass matrix) over DDS, recorded to MCAP, read back."""
import json

import numpy as np
import pytest

from arm_common import scenarios, system
from arm_recording.bag_reader import joint_state_arrays, read_bag
from arm_analysis.rrr.report import load_recording
from arm_bringup.systems.rrr import rrr_twin
from arm_control.rrr.planning import run_case
from arm_models.rrr.model import RrrParams, inverse_dynamics

from conftest import arm, assert_refused_before_start, topic_counts, validate_bag

SETTINGS = {"case": "1a", "mass_matrix": "published", "k_t": 0.5}


@pytest.fixture(scope="module")
def run_1a(tmp_path_factory):
    out = tmp_path_factory.mktemp("rrr") / "1a"
    sets = [arg for k, v in SETTINGS.items() for arg in ("--set", f"{k}={v}")]
    proc = arm("run", "rrr-square", *sets, "--out", str(out), timeout=300)
    validate_bag(out)  # outside the per-test tmp_path the autouse check does not see it
    return out, proc


def test_case_1a_reproduces_table_4_from_the_recording(run_1a):
    out, proc = run_1a
    report = json.loads((out / "report.json").read_text())
    offline = run_case("1a", RrrParams(mass_matrix="published")).trajectory
    rec = load_recording(out)
    # The reference node hands out the planner's samples: the recorded planned torques are the offline ones.
    assert np.array_equal(rec.tau_planned, offline.tau) and np.array_equal(rec.q_ref, offline.q)
    assert report["E"] == offline.E and report["tau_max"] == offline.tau_max.tolist()
    assert report["E"] == pytest.approx(51.03, rel=5e-3)
    assert report["published"]["E"] == 51.03 and abs(report["published"]["E_relative_difference"]) < 5e-3
    assert report["case"] == "1a" and report["k"] == 0.0 and report["alpha_1a_deg"] == 0.0
    assert report["mass_matrix"] == "published" and report["samples"] == report["steps"] == 2001
    # Applied: the rigid arm's inverse dynamics of the reference plus a small PD part; currents are τ / k_t.
    ideal = inverse_dynamics(offline.q, offline.qd, offline.qdd, RrrParams())
    assert np.max(np.abs(rec.tau_applied - ideal)) < 0.5
    assert report["E_applied"] == pytest.approx(report["E"], rel=5e-3)
    assert report["tracking"]["joint_max_rad"] < 1e-3 and report["tracking"]["ee_max_m"] < 2e-3
    # A loaded machine may make the sim re-send a state (a CI run under load re-sent state 0 four times while
    # the driver still matched): each copy is recorded, and the offline equality above shows none was applied.
    counts = report["counts"]
    assert counts["rejected"] == counts["saturated"] == 0 and counts["stale"] <= counts["retransmits"]
    assert topic_counts(out)["/joint_states"] == 2002 + counts["retransmits"]
    assert "| published (Table 4) | 51.03 |" in proc.stdout
    assert {p.name for p in out.glob("*.png")} == {"torques.png", "arm_square.png", "tracking.png"}
    assert {p.stem for p in (out / "run" / "logs").iterdir()} == {
        "recorder", "rrr_reference", "rrr_controller", "current_driver", "sim"}


def test_recording_equals_the_numpy_twin_bit_for_bit(run_1a):
    out, _ = run_1a
    twin = rrr_twin(system.resolve("rrr", scenarios.load("rrr-square").with_overrides(SETTINGS).settings))
    bag = read_bag(out, topics=["/joint_states", "/arm/motor_current"])
    states = joint_state_arrays(bag, "/joint_states")
    assert len(states.stamps_ns) == len(twin.t) == 2002
    assert np.array_equal(states.position, twin.x[:, :3]) and np.array_equal(states.velocity, twin.x[:, 3:])
    drive = joint_state_arrays(bag, "/arm/motor_current")
    assert np.array_equal(drive.effort[:2001], twin.current)
    # /joint_states effort: the torque held over the step that led to the state (zero before the first).
    assert np.array_equal(states.effort[1:], 0.5 * twin.current)


def test_unreachable_orientation_stops_before_any_process_starts(tmp_path):
    out = tmp_path / "bad"
    proc = arm("run", "rrr-square", "--set", "alpha_1a_deg=-30", "--out", str(out), check=False)
    assert_refused_before_start(proc, out)
    assert "'alpha_1a_deg' = -30" in proc.stderr and "[-24.295, 114.295] deg" in proc.stderr
