"""An arm from a URDF through the electrical and the switching drive, end to end: `arm run` as a user types it,
read back from the MCAP alone."""
import numpy as np
import pytest

from arm_analysis import load
from arm_analysis.drive import drive_trace
from arm_common import system
from arm_common.scenarios import load as load_scenario

from stack_helpers import arm, recorded_joint_states, topic_counts, twin_joint_states, validate_bag

# flex2 written as a URDF, moved by pd_gravity (its file gives no velocity limit for the LQR's design rule and
# no current limit for the bandwidth rule: the loops' bandwidth is given).
FLEX2 = {"urdf": "flex2", "controller": "pd_gravity", "bandwidth": [30.0, 30.0], "q0": [0.0, 0.0],
         "set_point": [0.5, -0.3], "move_start": 0.0, "move_time": 0.3, "duration": 0.3}
STEPS = 300


def sets(settings: dict) -> list[str]:
    """--set key=value as a user types them (a list as [a,b])."""
    text = {k: "[" + ",".join(map(str, v)) + "]" if isinstance(v, list) else str(v) for k, v in settings.items()}
    return [a for k, v in text.items() for a in ("--set", f"{k}={v}")]


@pytest.mark.parametrize("mode", ["electrical", "switching"])
def test_a_urdf_arms_motors_run_through_the_drive_and_equal_the_twin(bags, mode):
    out = bags / mode
    proc = arm("run", "urdf-point", *sets({**FLEX2, "mode": mode}), "--no-plots", "--out", str(out))
    assert proc.returncode == 0
    validate_bag(out)
    counts = topic_counts(out)
    assert counts["/arm/drive"] >= STEPS and counts["/arm/motor_current"] >= STEPS
    rec = load(out)
    trace = drive_trace(rec.topic("/arm/drive"), int(rec.joint_states.stamps_ns[-1]))
    assert trace.motors == ["motor1", "motor2"] and len(trace.t) == STEPS
    # What reached the motors over each step is the armature's mean current of that step.
    held = rec.topic("/arm/motor_current").at(trace_stamps(trace)).columns("effort", trace.motors)
    assert np.array_equal(held, trace.values["i_mean"])
    # The back-EMF was fed: the bridge's mean voltage carries k_b ω besides R_a i (flex2: 1 Ω, k_b = 0.8).
    ohmic = 1.0 * trace.values["i_mean"]
    assert np.max(np.abs(trace.values["v_mean"] - ohmic)) > 0.1
    # And the stack's states are the twin's, bit for bit, in this mode as in the ideal one.
    settings = load_scenario("urdf-point").with_overrides({**FLEX2, "mode": mode}).settings
    names, stamps, position, velocity = twin_joint_states("urdf", system.resolve("urdf", settings))
    recorded = recorded_joint_states(out)
    assert list(recorded.names) == names
    assert np.array_equal(recorded.position, position) and np.array_equal(recorded.velocity, velocity)


def trace_stamps(trace) -> np.ndarray:
    return np.round(trace.t * 1e9).astype(np.int64)
