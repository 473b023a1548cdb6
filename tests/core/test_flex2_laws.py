"""The control laws as plain classes: LQR-PID, gravity feedforward, references, the windowed analysis."""
import math

import numpy as np
import pytest

from arm_analysis.flex2.analysis import compare, windowed_extremes
from arm_control.flex2.feedforward import LastFeedforward, feedforward_current
from arm_control.flex2.lqr_pid import LqrPid
from arm_control.flex2.references import reference
from arm_models.flex2 import model as fm


def test_pd_current_is_K_times_the_error_and_the_policy_law_carries_K():
    K = np.arange(16.0).reshape(2, 8)
    law = LqrPid(K)
    x, x_ref = np.ones(8), np.full(8, 3.0)
    assert np.array_equal(law.current(x, x_ref), K @ np.full(8, 2.0))
    policy = law.law(x_ref, np.zeros(8))
    assert np.array_equal(policy.gain, K) and np.array_equal(policy.current, [0.0, 0.0])
    assert np.allclose(policy.current_at(x, 0.0), law.current(x, x_ref))


def test_integral_accumulates_position_errors_only_and_enters_the_current():
    Ki = np.array([[1.0, 0, 0, 0], [0, 0, 0, 2.0]])
    law = LqrPid(np.zeros((2, 8)), Ki)
    x_ref = np.array([1.0, 5.0, 0, 0, 0, 0, 3.0, 7.0])
    law.integrate(np.zeros(8), x_ref, 0.1)
    assert np.allclose(law.z, [0.1, 0.0, 0.0, 0.3])
    assert np.allclose(law.current(x_ref, x_ref), [0.1, 0.6])


def test_integral_freezes_while_a_saturated_motor_would_be_pushed_further():
    law = LqrPid(np.zeros((2, 8)), np.eye(2, 4), current_limit=10.0)
    law.integrate(np.zeros(8), np.ones(8), 0.1, applied_current=np.array([10.0, 0.0]))
    assert np.array_equal(law.z, np.zeros(4))
    law.integrate(np.zeros(8), np.ones(8), 0.1, applied_current=np.array([5.0, 0.0]))
    assert np.allclose(law.z, [0.1, 0.1, 0.1, 0.1])


def test_integral_runs_without_an_applied_current_and_freezes_only_for_the_saturated_motor():
    law = LqrPid(np.zeros((2, 8)), np.eye(2, 4), current_limit=10.0)
    law.integrate(np.zeros(8), np.ones(8), 0.1)          # no applied current known: plain integration
    assert np.allclose(law.z, [0.1] * 4)
    # Motor 1 sits at −10 A and the integral pulls it back (growth +); motor 2 is free: no freeze.
    law.integrate(np.zeros(8), np.ones(8), 0.1, applied_current=np.array([-10.0, 3.0]))
    assert np.allclose(law.z, [0.2] * 4)


def lqr_pid_config(**values):
    from arm_common.parameters import validate
    from arm_control.flex2.parameters import LQR_PID_PARAMETERS
    return validate(LQR_PID_PARAMETERS, values)


def test_law_from_config_records_the_published_design_it_runs():
    from arm_control.flex2 import gains
    from arm_control.flex2.lqr_pid import law_from_config
    c = lqr_pid_config()
    law, record = law_from_config(c)
    expected = gains.design(fm.Flex2Params.from_config(c), "published")
    assert np.array_equal(law.K, expected["K"]) and law.Ki is None and law.current_limit == math.inf
    assert record == {**{k: v for k, v in expected.items() if k != "K"}, "K": expected["K"].tolist(), "Ki": None,
                      "command": "policy"}


def test_law_from_config_with_the_integral_a_limit_and_zoh():
    from arm_control.flex2 import gains
    from arm_control.flex2.lqr_pid import law_from_config
    c = lqr_pid_config(integral=True, current_limit=50.0, command="zoh")
    law, record = law_from_config(c)
    params = fm.Flex2Params.from_config(c)
    assert np.array_equal(law.Ki, gains.integral_gain(law.K, *gains.operating_linearisation(params)))
    assert law.current_limit == 50.0 and record["Ki"] == law.Ki.tolist() and record["command"] == "zoh"


@pytest.mark.parametrize("design", ["lqr", "dlqr"])
def test_law_from_config_designs_with_the_configured_weights_and_period(design):
    from arm_control.flex2 import gains
    from arm_control.flex2.lqr_pid import law_from_config
    Q, R = [1e6, 1.0, 1e6, 1.0, 1e4, 1e-2, 1e4, 1e-2], [0.5, 2.0]
    c = lqr_pid_config(gains=design, Ts=2e-3, **{f"{design}_Q": Q, f"{design}_R": R})
    law, record = law_from_config(c)
    expected = gains.design(fm.Flex2Params.from_config(c), design, 2e-3, np.diag(Q), np.diag(R))
    assert np.array_equal(law.K, expected["K"])
    assert record["Q"] == Q and record["R"] == R and record["Ts"] == 2e-3 and record["gains"] == design
    default = gains.design(fm.Flex2Params.from_config(c), design, 2e-3)["K"]
    assert not np.allclose(law.K, default)               # the weights were used, not the defaults


def test_physical_feedforward_holds_the_reference_against_gravity():
    p = fm.Flex2Params(variant="physical")
    x_ref, _ = reference("point", 0.0)
    U = feedforward_current(p, "physical", x_ref)
    assert np.allclose(U * p.k_t, fm.gravity(p, x_ref[0], x_ref[2]))
    # A second method, independent of the model's code: the gradient (central differences) of eq 2.40's potential
    # V = m1 g L1 cos θ1 + m2 g (L1 cos θ1 + L2 cos(θ1 + θ2)), written out here; U = ∂V/∂θ / k_t.
    def V(th1, th2):
        return p.m1 * p.g * p.L1 * np.cos(th1) + p.m2 * p.g * (p.L1 * np.cos(th1) + p.L2 * np.cos(th1 + th2))
    th1, th2, h = x_ref[0], x_ref[2], 1e-6
    dV = np.array([V(th1 + h, th2) - V(th1 - h, th2), V(th1, th2 + h) - V(th1, th2 - h)]) / (2 * h)
    assert np.allclose(U, dV / p.k_t, rtol=1e-7)


def test_published_feedforward_is_eq_2_50_as_printed():
    p = fm.Flex2Params(variant="published")
    x_ref, _ = reference("point", 0.0)
    G = fm.gravity(p, x_ref[0], x_ref[2])
    P = fm.link_inverse_inertia(p, x_ref[2])
    assert np.allclose(feedforward_current(p, "published", x_ref), [P[0] @ G, P[1] @ G])


def test_the_last_feedforward_is_the_feedforward_of_each_reference_asked_for():
    p = fm.Flex2Params()
    last = LastFeedforward(p, "published")
    for t in (0.0, 0.0, 0.5, 0.5, 0.0):      # repeated and changed references
        x_ref, _ = reference("rotating", t)
        np.testing.assert_array_equal(last(x_ref), feedforward_current(p, "published", x_ref))
    with pytest.raises(ValueError):
        last(x_ref)[0] = 1.0                  # handed out again: nobody may change it


def test_rotating_reference_and_its_rate_are_consistent_and_unwrapped():
    t, h = 17.3, 1e-6
    x, rate = reference("rotating", t)
    x2, _ = reference("rotating", t + h)
    assert np.allclose((x2 - x) / h, rate, atol=1e-5)
    assert x[2] == pytest.approx(math.sin(t) + t) and x[2] > 2 * math.pi


def test_windowed_extremes_keep_the_sign_of_the_largest_sample_in_the_window():
    t = np.linspace(0, 20, 2001)
    e = np.zeros((len(t), 8))
    e[:, 0] = np.where(t < 15, 5.0, -0.3 + 0.01 * (t - 15))    # large before the window
    e[:, 2] = 0.2 * np.sin(t)
    out = windowed_extremes(t, e, (15.0, 20.0))
    assert out["e1"] == {"max_abs": pytest.approx(0.3), "signed": pytest.approx(-0.3)}
    assert out["e3"]["signed"] == pytest.approx(0.2 * np.sin(t[(t >= 15)])[np.argmax(np.abs(np.sin(t[t >= 15])))])
    row = compare(out, {"e1": -0.25})["e1"]
    assert row["relative_difference"] == pytest.approx(-0.2) and row["same_sign"]
