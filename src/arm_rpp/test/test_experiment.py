"""arm_rpp.experiment: one joint's closed loop from rest, the source's step experiment without middleware."""
import numpy as np
import pytest

from arm_analysis.step_metrics import step_metrics
from arm_rpp.controller import PID_FORM_OF
from arm_rpp.experiment import (STEP_REFERENCE, format_step_table, joint_name, make_law, simulate_step,
                               step_table)
from arm_rpp.pid_forms import FORMS, TABLE2_GAINS, pid_tf


def test_simulate_step_shapes_and_rest_start():
    t, y, u = simulate_step("joint3", "pid_parallel", 1.0, 0.01)
    assert t.shape == y.shape == u.shape == (101,)
    assert y[0] == 0.0 and t[-1] == pytest.approx(1.0)
    with pytest.raises(ValueError):
        simulate_step(4, "pid_parallel", 1.0, 0.01)
    with pytest.raises(ValueError):
        make_law("joint1", "fuzzy")


@pytest.mark.parametrize("controller", ["pid_parallel", "pid_interactive"])
def test_pid_forms_cannot_run_on_the_printed_joint2_model(controller):
    """−24.513/s² reverses the sign of the loop: the Table 2 PIDs are unstable on it."""
    gains = FORMS[PID_FORM_OF[controller]](*TABLE2_GAINS["joint2"])
    cn, cd = pid_tf(gains)
    characteristic = np.polyadd(np.polymul(cd, [1.0, 0.0, 0.0]), np.polymul(cn, [-24.513]))
    assert max(np.roots(characteristic).real) > 0
    t, y, _ = simulate_step("joint2", controller, 0.5, 1e-3, model="printed_state_space")
    assert y[-1] < -10.0  # runs away from the reference +10


def test_a_joint_by_its_name_or_the_sources_number():
    assert [joint_name(j) for j in ("joint1", 1, 2, np.int64(3))] == ["joint1", "joint1", "joint2", "joint3"]
    for bad in (0, 4, "joint4", 1.0, "1"):
        with pytest.raises(ValueError, match=r"^joint must be one of \('joint1', 'joint2', 'joint3'\) or 1\.\.3, got "):
            joint_name(bad)


def test_the_step_is_the_sources_step_of_10():
    assert STEP_REFERENCE == 10.0
    _, y, _ = simulate_step(2, "pid_parallel", 20.0, 1e-2)
    assert y[-1] == pytest.approx(10.0, abs=0.2)


def test_one_joints_loop_from_rest_by_hand():
    """Joint 2's G2 = 2/(2s² + 1) under a law that holds u = 1: the exact zoh step of q̈ = (2u − q)/2 from rest,
    q(t) = 2 (1 − cos(t/√2)), sampled; the law sees the reference, the joint's state and its position."""
    seen = []

    def hold_one(r, x, y, dt):
        seen.append((r, x.copy(), y, dt))
        return 1.0
    t, y, u = simulate_step("joint2", hold_one, 0.3, 0.1, reference=3.0)
    np.testing.assert_allclose(t, [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(y, 2 * (1 - np.cos(t / np.sqrt(2))), rtol=1e-12, atol=1e-15)
    assert u.tolist() == [1.0] * 4
    assert [s[0] for s in seen] == [3.0] * 4 and [s[3] for s in seen] == [0.1] * 4
    assert [s[2] for s in seen] == y.tolist() and all(s[1][0] == s[2] for s in seen)


def test_the_plant_model_defaults_to_the_controllers_design_model():
    pid_on_tf = simulate_step("joint3", "pid_parallel", 0.05, 1e-3)
    pid_on_printed = simulate_step("joint3", "pid_parallel", 0.05, 1e-3, model="printed_state_space")
    assert not np.array_equal(pid_on_tf[1], pid_on_printed[1])
    lqr = simulate_step("joint3", "lqr", 0.05, 1e-3)
    lqr_printed = simulate_step("joint3", "lqr", 0.05, 1e-3, model="printed_state_space")
    np.testing.assert_array_equal(lqr[1], lqr_printed[1])
    custom = simulate_step("joint3", lambda r, x, y, dt: 1.0, 0.05, 1e-3)
    custom_tf = simulate_step("joint3", lambda r, x, y, dt: 1.0, 0.05, 1e-3, model="transfer_function")
    np.testing.assert_array_equal(custom[1], custom_tf[1])


def test_the_controllers_options_reach_its_joint():
    limited = simulate_step("joint1", "pid_parallel", 0.05, 1e-3, effort_limit=5.0)
    assert np.max(np.abs(limited[2])) == 5.0
    law = make_law(1, "pid_parallel", effort_limit=5.0)
    assert law(10.0, np.zeros(2), 0.0, 1e-3) == 5.0


@pytest.mark.parametrize("duration, dt", [(0.0, 1e-3), (1.0, 0.0), (-1.0, 1e-3)])
def test_a_run_needs_a_positive_duration_and_step(duration, dt):
    with pytest.raises(ValueError, match=rf"^duration and dt must be > 0, got {duration!r}, {dt!r}$"):
        simulate_step("joint1", "lqr", duration, dt)


def test_the_step_table_and_its_markdown():
    table = step_table(duration=3.0, dt=1e-2, controllers=("pid_interactive",))
    assert list(table) == [("joint1", "pid_interactive"), ("joint2", "pid_interactive"), ("joint3", "pid_interactive")]
    t, y, u = simulate_step("joint2", "pid_interactive", 3.0, 1e-2)
    assert table[("joint2", "pid_interactive")] == step_metrics(t, y, u, target=10.0)
    text = format_step_table(table).splitlines()
    assert text[0] == "| joint | controller | overshoot % | rise 10-90 % [s] | settling 2 % [s] | peak abs u | RMS u |"
    assert text[1] == "|---|---|---|---|---|---|---|" and len(text) == 5
    m = table[("joint3", "pid_interactive")]
    assert text[4] == (f"| joint3 | pid_interactive | {m.overshoot_pct:.2f} | {m.rise_time:.3f} | "
                       f"{m.settling_time:.3f} | {m.peak_abs_u:.4g} | {m.rms_u:.4g} |")
