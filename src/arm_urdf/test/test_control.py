"""An arm from a URDF on arm_control's generic nodes: the law each `controller` asks for, designed about the set
point, and how the lqr_pid node drives it (arm_urdf.control)."""
from __future__ import annotations

import numpy as np
import pytest

from arm_common.parameters import validate
from arm_control.control_design import node_schema
from arm_urdf import control
from arm_urdf.configured_arm import arm_from_config

pytest.importorskip("pinocchio")


def feedback_config(**changes):
    return validate(node_schema("urdf", "feedback")[1:], {"urdf": "rrr", "q0": [0.4, 0.8, -0.5], **changes})


def test_the_lqr_is_designed_about_the_set_point_without_its_own_feedforward():
    law, record = control.feedback(feedback_config(set_point=[0.2, 0.1, 0.0]))
    model = arm_from_config({"urdf": "rrr"})
    x_star, i_star = model.equilibrium(np.array([0.2, 0.1, 0.0]))
    assert record["law"] == "lqr" and record["feedforward"] == "none" and record["Ts"] == 0.001
    assert np.allclose(record["x_star"], x_star) and np.allclose(record["i_star"], i_star)
    # On its set point, at rest, the feedback adds nothing: the feedforward node holds gravity.
    assert np.allclose(law.current(x_star, x_star), 0.0, atol=1e-12)
    assert record["motor_links"] == {"motor1": "joint1", "motor2": "joint2", "motor3": "joint3"}


def test_a_continuous_design_is_asked_by_name():
    _, record = control.feedback(feedback_config(lqr_design="continuous"))
    assert record["Ts"] is None


def test_pd_with_gravity_compensation_holds_its_pose_with_the_gravity_current():
    law, record = control.feedback(feedback_config(controller="pd_gravity"))
    model = arm_from_config({"urdf": "rrr"})
    x_star, i_star = model.equilibrium(np.array([0.4, 0.8, -0.5]))
    assert record["law"] == "pd_gravity"
    assert np.allclose(law.current(x_star, x_star), i_star, rtol=1e-12)


def test_computed_torque_reads_the_references_acceleration_from_its_rate():
    law, _ = control.feedback(feedback_config(controller="computed_torque"))
    model = arm_from_config({"urdf": "rrr"})
    x = model.state(np.array([0.4, 0.8, -0.5]))
    rate = np.zeros_like(x)
    rate[1::2] = [1.0, -2.0, 0.5]                      # q̈_d
    accelerating, resting = law.current(x, x, rate), law.current(x, x)
    q = x[0::2]
    expected = model.mass(q) @ np.array([1.0, -2.0, 0.5]) / model.torque_per_current
    assert np.allclose(accelerating - resting, expected, rtol=1e-10)


def test_the_integral_state_survives_a_redesign_only_into_a_law_that_has_one():
    law, _ = control.feedback(feedback_config(integral=True))
    model = arm_from_config({"urdf": "rrr"})
    x_star, _ = model.equilibrium(np.array([0.4, 0.8, -0.5]))
    off = x_star.copy()
    off[0] += 0.01
    law.integrate(off, x_star, 0.001)
    assert law.z[0] == pytest.approx(-1e-5)            # ż = q̃ − q
    again, _ = control.feedback(feedback_config(integral=True))
    again.z = law.z
    assert np.array_equal(again.z, law.z)
    pd, _ = control.feedback(feedback_config(controller="pd_gravity"))
    pd.z = law.z                                       # no integral: nothing to keep
    assert pd.z is None


def test_the_feedforward_is_the_gravity_current_of_the_references_links():
    model = arm_from_config({"urdf": "rrr"})
    current_of = control.feedforward({"urdf": "rrr"})
    x_ref = model.state(np.array([0.3, -0.2, 0.1]))
    assert np.allclose(current_of(x_ref), model.gravity(np.array([0.3, -0.2, 0.1])) / model.torque_per_current)


def test_the_names_are_the_published_joints_and_the_motors():
    assert control.names({"urdf": "flex1"}) == (("link", "motor"), ("motor",))


def test_the_bandwidth_given_sets_each_motors_loop():
    """PD on the inertia each motor moves (rrr: direct drives of 1 N·m/A): K_p = J ω², K_d = 2 ζ J ω, ζ = 1."""
    q = np.array([0.4, 0.8, -0.5])
    J = np.diag(arm_from_config({"urdf": "rrr"}).mass(q))
    law, record = control.feedback(feedback_config(controller="pd_gravity", bandwidth=[10.0, 20.0, 30.0]))
    assert record["bandwidth"] == [10.0, 20.0, 30.0] and record["bandwidth_given"] is True
    np.testing.assert_allclose(record["Kp"], J * np.array([100.0, 400.0, 900.0]), rtol=1e-12)
    np.testing.assert_allclose(record["Kd"], 2.0 * J * np.array([10.0, 20.0, 30.0]), rtol=1e-12)
    _, ct = control.feedback(feedback_config(controller="computed_torque", bandwidth=[5.0, 6.0, 7.0]))
    assert ct["law"] == "computed_torque" and ct["bandwidth"] == [5.0, 6.0, 7.0]
    np.testing.assert_allclose(ct["Kp"], [25.0, 36.0, 49.0], rtol=1e-12)     # the error's ë + K_d ė + K_p e = 0
    _, rule = control.feedback(feedback_config(controller="pd_gravity"))
    assert rule["bandwidth_given"] is False


def test_the_design_rules_fraction_and_the_integral_time_reach_the_lqr():
    """Bryson's rule weights a position error by 1 / (fraction · range)²: a tenth of the fraction, a hundred
    times the weight. An integral weighted as the error itself over T (∫e ≈ e T) weighs q_e / T²: T four times
    shorter, sixteen times the weight."""
    _, coarse = control.feedback(feedback_config(position_fraction=0.1))
    _, fine = control.feedback(feedback_config(position_fraction=0.01))
    assert coarse["position_fraction"] == 0.1 and fine["position_fraction"] == 0.01
    np.testing.assert_allclose(np.asarray(fine["Q"])[0::2], 100.0 * np.asarray(coarse["Q"])[0::2], rtol=1e-12)
    _, short = control.feedback(feedback_config(integral=True, integral_time=0.5))
    _, long = control.feedback(feedback_config(integral=True, integral_time=2.0))
    assert short["Q_integral"] is not None and short["Ki"] is not None
    np.testing.assert_allclose(np.asarray(short["Q_integral"]), 16.0 * np.asarray(long["Q_integral"]), rtol=1e-12)


def test_the_design_record_says_zoh_and_the_reference_is_the_arms():
    from arm_urdf import references
    _, record = control.feedback(feedback_config())
    assert record["command"] == "zoh"
    cfg = {**feedback_config(), "reference": "point", "set_point": [0.2, 0.1, 0.0], "move_start": 0.0,
           "move_time": 1.0, "trajectory": ""}
    x_ref, rate = control.CONTROL.reference(cfg, 0.4)
    expected = references.reference(arm_from_config(cfg), cfg, 0.4)
    np.testing.assert_array_equal(x_ref, expected[0])
    np.testing.assert_array_equal(rate, expected[1])
