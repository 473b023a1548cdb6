"""The generic LQR-PID law (arm_control.lqr_pid) on an arm other than flex2: a three-joint arm, state
x = (q1, q̇1, q2, q̇2, q3, q̇3), two motors, integral action on q1 and q3 only; every expected value by hand."""
import math

import numpy as np
import pytest

from arm_control.lqr_pid import LqrPid

K = np.array([[4.0, 1.0, 0.0, 0.0, 2.0, 0.5],      # motor a: on q1 and q3
              [0.0, 0.0, 3.0, 0.25, 0.0, 0.0]])    # motor b: on q2
KI = np.array([[10.0, 0.0],                         # ∫e_q1 drives motor a, ∫e_q3 motor b
               [0.0, -2.0]])
INTEGRATED = [0, 4]
X = np.array([0.5, 1.0, -1.0, 0.0, 2.0, -2.0])
X_REF = np.array([1.0, 0.0, 0.0, 4.0, 1.5, -1.0])   # e = (0.5, −1, 1, 4, −0.5, 1)


def test_the_error_is_reference_minus_state():
    assert LqrPid(K).error(X, X_REF).tolist() == [0.5, -1.0, 1.0, 4.0, -0.5, 1.0]


def test_without_integral_action_the_current_is_k_times_the_error():
    law = LqrPid(K)
    # a: 4·0.5 + 1·(−1) + 2·(−0.5) + 0.5·1 = 0.5;  b: 3·1 + 0.25·4 = 4
    assert law.current(X, X_REF).tolist() == [0.5, 4.0]
    assert law.Ki is None and law.integral_current().tolist() == [0.0, 0.0]
    law.integrate(X, X_REF, 0.1)                                   # nothing to integrate
    assert law.z.tolist() == [0.0, 0.0, 0.0] and law.current(X, X_REF).tolist() == [0.5, 4.0]


def test_by_default_every_position_is_integrated():
    law = LqrPid(K, np.zeros((2, 3)))
    assert law.integrated == [0, 2, 4] and law.z.tolist() == [0.0, 0.0, 0.0]
    law.integrate(X, X_REF, 0.5)
    assert law.z.tolist() == [0.25, 0.5, -0.25]                     # (0.5, 1, −0.5) · 0.5 s


def test_the_chosen_entries_integrate_by_forward_euler_and_their_current_adds():
    law = LqrPid(K, KI, integrated=INTEGRATED)
    assert law.z.tolist() == [0.0, 0.0]
    law.integrate(X, X_REF, 0.1)
    law.integrate(X, X_REF, 0.1)
    assert np.allclose(law.z, [0.1, -0.1], rtol=0, atol=1e-15)     # e_q1 = 0.5, e_q3 = −0.5, twice 0.1 s
    # K_i z = (10·0.1, −2·(−0.1)) = (1, 0.2), on top of the PD part (0.5, 4)
    assert np.allclose(law.integral_current(), [1.0, 0.2], rtol=0, atol=1e-14)
    assert np.allclose(law.current(X, X_REF), [1.5, 4.2], rtol=0, atol=1e-14)


def test_the_policy_law_hands_the_drive_k_the_reference_its_rate_and_the_held_integral_current():
    law = LqrPid(K, KI, integrated=INTEGRATED)
    law.integrate(X, X_REF, 0.1)
    rate = np.array([0.0, 1.0, 4.0, 0.0, -1.0, 0.0])
    policy = law.law(X_REF, rate)
    assert np.array_equal(policy.gain, K) and policy.reference.tolist() == X_REF.tolist()
    assert policy.reference_rate.tolist() == rate.tolist() and np.allclose(policy.current, [0.5, 0.1])
    assert policy.current_limit == math.inf
    # executed at the step's start, it is the zoh current
    assert np.allclose(policy.current_at(X, 0.0), law.current(X, X_REF), rtol=0, atol=1e-14)


def test_arrays_are_taken_as_floats():
    law = LqrPid([[1, 2]], [[3]], current_limit=5.0)
    assert law.K.dtype == float and law.Ki.dtype == float and law.current_limit == 5.0
    assert law.current([0, 0], [1, 1]).tolist() == [3.0]


LIMITED = dict(current_limit=10.0, integrated=INTEGRATED)


def test_the_integral_freezes_while_a_saturated_motor_would_be_pushed_further():
    law = LqrPid(K, KI, **LIMITED)
    # dz = (0.05, −0.05): growth K_i dz = (0.5, 0.1), both positive; motor a sits at +10 A: frozen
    law.integrate(X, X_REF, 0.1, applied_current=np.array([10.0, 0.0]))
    assert law.z.tolist() == [0.0, 0.0]
    law.integrate(X, X_REF, 0.1, applied_current=np.array([-3.0, 12.0]))   # motor b at +12 A: frozen too
    assert law.z.tolist() == [0.0, 0.0]


def test_the_integral_runs_when_it_pulls_a_saturated_motor_back_or_nothing_is_saturated():
    law = LqrPid(K, KI, **LIMITED)
    law.integrate(X, X_REF, 0.1, applied_current=np.array([-10.0, 0.0]))  # at −10 A, growth +: back inside
    assert np.allclose(law.z, [0.05, -0.05], rtol=0, atol=1e-15)
    law.integrate(X, X_REF, 0.1, applied_current=np.array([9.99, -9.99]))  # inside the limit
    assert np.allclose(law.z, [0.1, -0.1], rtol=0, atol=1e-15)
    law.integrate(X, X_REF, 0.1)                                           # no applied current known
    assert np.allclose(law.z, [0.15, -0.15], rtol=0, atol=1e-15)


def test_without_a_limit_the_integral_never_freezes():
    law = LqrPid(K, KI, integrated=INTEGRATED)
    law.integrate(X, X_REF, 0.1, applied_current=np.array([1e9, 1e9]))
    assert np.allclose(law.z, [0.05, -0.05], rtol=0, atol=1e-15)


@pytest.mark.parametrize("applied", [[10.0, 0.0], [0.0, 10.0]])
def test_a_growth_of_zero_is_not_a_push(applied):
    """Only a growth with the sign of the saturated current freezes: none (sign 0) never does."""
    law = LqrPid(K, np.zeros((2, 2)), **LIMITED)
    law.integrate(X, X_REF, 0.1, applied_current=np.array(applied))
    assert np.allclose(law.z, [0.05, -0.05], rtol=0, atol=1e-15)
