"""flex2's control design for arm_control's nodes (arm_flex2.control): the law of an lqr_pid configuration and
its design record, the live weights, the feedforward and reference of its nodes.

The first four tests are of arm_control.lqr_pid's LqrPid, the law itself (their place is arm_control's tests)."""
import math

import numpy as np
import pytest

from arm_control.lqr_pid import LqrPid
from arm_flex2 import model as fm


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
    from arm_flex2.control_parameters import LQR_PID_PARAMETERS
    return validate(LQR_PID_PARAMETERS, values)


def test_law_from_config_records_the_published_design_it_runs():
    from arm_flex2 import gains
    from arm_flex2.control import law_from_config
    c = lqr_pid_config()
    law, record = law_from_config(c)
    expected = gains.design(fm.Flex2Params.from_config(c), "published")
    assert np.array_equal(law.K, expected["K"]) and law.Ki is None and law.current_limit == math.inf
    assert record == {**{k: v for k, v in expected.items() if k != "K"}, "K": expected["K"].tolist(), "Ki": None,
                      "command": "policy"}


def test_law_from_config_with_the_integral_a_limit_and_zoh():
    from arm_flex2 import gains
    from arm_flex2.control import law_from_config
    c = lqr_pid_config(integral=True, current_limit=50.0, command="zoh")
    law, record = law_from_config(c)
    params = fm.Flex2Params.from_config(c)
    assert np.array_equal(law.Ki, gains.integral_gain(law.K, *gains.operating_linearisation(params)))
    assert law.current_limit == 50.0 and record["Ki"] == law.Ki.tolist() and record["command"] == "zoh"


@pytest.mark.parametrize("design", ["lqr", "dlqr"])
def test_law_from_config_designs_with_the_configured_weights_and_period(design):
    from arm_flex2 import gains
    from arm_flex2.control import law_from_config
    Q, R = [1e6, 1.0, 1e6, 1.0, 1e4, 1e-2, 1e4, 1e-2], [0.5, 2.0]
    c = lqr_pid_config(gains=design, Ts=2e-3, **{f"{design}_Q": Q, f"{design}_R": R})
    law, record = law_from_config(c)
    expected = gains.design(fm.Flex2Params.from_config(c), design, 2e-3, np.diag(Q), np.diag(R))
    assert np.array_equal(law.K, expected["K"])
    assert record["Q"] == Q and record["R"] == R and record["Ts"] == 2e-3 and record["gains"] == design
    default = gains.design(fm.Flex2Params.from_config(c), design, 2e-3)["K"]
    assert not np.allclose(law.K, default)               # the weights were used, not the defaults


def test_integral_action_with_a_redesigned_K_is_refused_naming_the_gains():
    # The published K_i keeps no redesigned loop free of unstable poles (it belongs to the published K).
    with pytest.raises(ValueError, match=r"^parameter 'gains' = 'dlqr' with integral action: neither sign of the "
                                         r"published K_i .*\(the published K_i belongs to the published K\)$"):
        from arm_flex2.control import law_from_config
        law_from_config(lqr_pid_config(gains="dlqr", integral=True, variant="physical"))


def test_only_the_weights_of_the_design_in_use_may_change_live():
    from arm_flex2.control import DESIGN_WEIGHTS, check_weight_change
    assert DESIGN_WEIGHTS == {"lqr": ("lqr_Q", "lqr_R"), "dlqr": ("dlqr_Q", "dlqr_R")}
    running = lqr_pid_config(gains="lqr")
    check_weight_change(running, {**running, "lqr_Q": [1.0] * 8, "lqr_R": [2.0, 2.0]})   # in use: accepted
    check_weight_change(running, dict(running))                                         # nothing changed
    with pytest.raises(ValueError, match=r"^dlqr_R do not apply to gains='lqr' \(live weights of this run: "
                                         r"lqr_Q, lqr_R\)$"):
        check_weight_change(running, {**running, "dlqr_R": [3.0, 3.0]})
    published = lqr_pid_config()
    with pytest.raises(ValueError, match=r"^dlqr_Q, lqr_Q do not apply to gains='published' \(live weights of this "
                                         r"run: none, K is the published one\)$"):
        check_weight_change(published, {**published, "lqr_Q": [1.0] * 8, "dlqr_Q": [1.0] * 8})


def test_the_feedforward_node_runs_the_configured_kind_on_the_configured_model():
    from arm_common.parameters import validate
    from arm_flex2.control import feedforward
    from arm_flex2.control_parameters import FEEDFORWARD_PARAMETERS
    from arm_flex2.feedforward import feedforward_current
    from arm_flex2.references import reference
    cfg = validate(FEEDFORWARD_PARAMETERS, {"feedforward": "physical", "m2": 0.4, "variant": "physical"})
    x_ref, _ = reference("point", 0.0)
    expected = feedforward_current(fm.Flex2Params(m2=0.4, variant="physical"), "physical", x_ref)
    assert np.array_equal(feedforward(cfg)(x_ref), expected)


def test_the_control_design_gives_arm_controls_nodes_flex2s_schemas_names_and_laws():
    from arm_common.parameters import validate
    from arm_flex2 import control_parameters as cp
    from arm_flex2.control import CONTROL, check_weight_change, feedforward, law_from_config
    from arm_flex2.model import JOINT_NAMES, MOTOR_NAMES
    assert (CONTROL.reference_parameters, CONTROL.feedback_parameters, CONTROL.feedforward_parameters) == \
        (cp.REFERENCE_PARAMETERS, cp.LQR_PID_PARAMETERS, cp.FEEDFORWARD_PARAMETERS)
    assert CONTROL.names({}) == (JOINT_NAMES, MOTOR_NAMES)
    assert (CONTROL.feedback, CONTROL.feedforward, CONTROL.check_feedback_change) == \
        (law_from_config, feedforward, check_weight_change)
    ref = validate(cp.REFERENCE_PARAMETERS, {"reference": "rotating", "set_point": [0.2, 0.0]})
    x, rate = CONTROL.reference(ref, 2.0)
    assert x[0] == x[4] == 0.2 and x[2] == pytest.approx(math.sin(2.0) + 2.0) and rate[3] == -math.sin(2.0)
