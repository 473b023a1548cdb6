"""The law a drive executes over a step (arm_common.motor_law): U(τ) = clip(i + K (x̃ + ẋ̃ τ − x), ±limit)."""
import math

import numpy as np

from arm_common.motor_law import MotorLaw

# One motor on a one-joint state x = (q, q̇): K = (2 A/rad, 0.5 A·s/rad).
LAW = MotorLaw(current=np.array([1.0]), gain=np.array([[2.0, 0.5]]), reference=np.array([1.0, 3.0]),
               reference_rate=np.array([3.0, -4.0]))


def test_a_zoh_law_is_its_held_current_whatever_the_state():
    law = MotorLaw(current=np.array([1.5, -2.0]))
    assert not law.has_feedback and law.current_limit == math.inf
    assert np.array_equal(law.current_at(np.array([9.0, 9.0]), 0.7), [1.5, -2.0])
    assert np.array_equal(law.unclipped_current(np.zeros(2), 0.0), [1.5, -2.0])


def test_a_policy_law_adds_the_gain_on_the_error_to_the_moving_reference():
    x = np.array([0.25, 1.0])
    assert LAW.has_feedback
    # τ = 0: 1 + 2 (1 − 0.25) + 0.5 (3 − 1) = 3.5; τ = 0.1: the reference is (1.3, 2.6): 1 + 2·1.05 + 0.5·1.6 = 3.9
    assert np.allclose(LAW.current_at(x, 0.0), [3.5], rtol=0, atol=1e-15)
    assert np.allclose(LAW.current_at(x, 0.1), [3.9], rtol=0, atol=1e-15)


def test_the_limit_clips_both_ways_and_the_clipped_inputs_are_saturated():
    limited = MotorLaw(LAW.current, LAW.gain, LAW.reference, LAW.reference_rate, current_limit=3.0)
    x = np.array([0.25, 1.0])
    assert np.array_equal(limited.current_at(x, 0.0), [3.0]) and limited.saturated(x, 0.0).all()
    assert np.allclose(limited.unclipped_current(x, 0.0), [3.5], rtol=0, atol=1e-15)
    far_ahead = np.array([5.0, 3.0])                       # 1 + 2 (1 − 5) = −7
    assert np.array_equal(limited.current_at(far_ahead, 0.0), [-3.0]) and limited.saturated(far_ahead, 0.0).all()
    inside = np.array([1.0, 3.0])                          # on the reference: U = 1 A
    assert np.array_equal(limited.current_at(inside, 0.0), [1.0]) and not limited.saturated(inside, 0.0).any()


def test_a_current_exactly_at_the_limit_counts_as_saturated():
    at_limit = MotorLaw(current=np.array([2.0, -2.0, 1.0]), current_limit=2.0)
    assert at_limit.saturated(np.zeros(1), 0.0).tolist() == [True, True, False]


def test_an_unlimited_law_never_clips_nor_saturates():
    huge = MotorLaw(current=np.array([1e300, -1e300]))
    assert np.array_equal(huge.current_at(np.zeros(1), 0.0), [1e300, -1e300])
    assert not huge.saturated(np.zeros(1), 0.0).any()


def test_current_limit_clips_the_executed_law():
    law = MotorLaw(current=np.zeros(2), gain=np.ones((2, 8)) * 1e6, reference=np.ones(8),
                   reference_rate=np.zeros(8), current_limit=50.0)
    assert np.all(law.current_at(np.zeros(8), 0.0) == 50.0)
    assert law.saturated(np.zeros(8), 0.0).all()
