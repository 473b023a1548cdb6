import math

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_motor_drive.driver import CurrentDriver, DriverConfig


def test_sums_feedback_and_feedforward_in_zoh():
    d = CurrentDriver(DriverConfig())
    law = d.compose(MotorLaw(current=np.array([1.0, 2.0])), np.array([0.5, -1.0]), 1e-3)
    assert np.array_equal(law.current, [1.5, 1.0]) and law.gain is None


def test_nan_and_huge_commands_are_rejected_counted_and_never_passed_on():
    d = CurrentDriver(DriverConfig(reject_above=1e6))
    good = d.compose(MotorLaw(current=np.array([1.0, 1.0])), None, 1e-3)
    bad = d.compose(MotorLaw(current=np.array([math.nan, 1.0])), None, 1e-3)
    assert np.array_equal(bad.current, good.current)      # hold the last good command
    huge = d.compose(MotorLaw(current=np.array([1.0, 1e7])), None, 1e-3)
    assert np.array_equal(huge.current, good.current)
    assert d.counters["rejected"] == 2 and "reject_above" in d.last_reject_reason
    d2 = CurrentDriver(DriverConfig(on_reject="zero"))
    assert np.array_equal(d2.compose(MotorLaw(current=np.array([math.inf, 0.0])), None, 1e-3).current, [0, 0])


def test_bad_feedforward_or_gain_is_rejected_too():
    d = CurrentDriver(DriverConfig())
    law = MotorLaw(current=np.zeros(2), gain=np.full((2, 8), math.nan), reference=np.zeros(8),
                   reference_rate=np.zeros(8))
    d.compose(law, None, 1e-3)
    d.compose(MotorLaw(current=np.zeros(2)), np.array([math.nan, 0.0]), 1e-3)
    assert d.counters["rejected"] == 2


def test_current_and_slew_limits_in_zoh():
    d = CurrentDriver(DriverConfig(current_limit=10.0, slew_rate=1000.0))
    first = d.compose(MotorLaw(current=np.array([50.0, -50.0])), None, 1e-3)
    assert np.array_equal(first.current, [10.0, -10.0])
    second = d.compose(MotorLaw(current=np.array([-50.0, -50.0])), None, 1e-3)
    assert np.array_equal(second.current, [9.0, -10.0])       # 1000 A/s · 1 ms
    assert d.counters["saturated"] == 2 and d.counters["slew_limited"] == 1


def test_policy_law_carries_the_limit_to_the_plant():
    d = CurrentDriver(DriverConfig(current_limit=20.0))
    fb = MotorLaw(current=np.array([1.0, 1.0]), gain=np.ones((2, 8)), reference=np.ones(8),
                  reference_rate=np.zeros(8))
    law = d.compose(fb, np.array([2.0, 3.0]), 1e-3)
    assert law.current_limit == 20.0 and np.array_equal(law.current, [3.0, 4.0])
    assert np.array_equal(law.gain, fb.gain)


def test_watchdog_law_is_zero_or_the_last_held_current_without_feedback():
    d = CurrentDriver(DriverConfig(current_limit=30.0))
    assert np.array_equal(d.watchdog_law("hold").current, [0.0, 0.0])      # nothing to hold yet
    fb = MotorLaw(current=np.array([1.0, 2.0]), gain=np.ones((2, 8)), reference=np.ones(8),
                  reference_rate=np.zeros(8))
    d.compose(fb, np.array([0.5, 0.5]), 1e-3)
    hold = d.watchdog_law("hold")
    assert hold.gain is None and np.array_equal(hold.current, [1.5, 2.5]) and hold.current_limit == 30.0
    assert np.array_equal(d.watchdog_law("zero").current, [0.0, 0.0])


def test_a_rejection_names_the_first_bad_part_and_its_value():
    d = CurrentDriver(DriverConfig(reject_above=100.0))
    assert d.last_reject_reason == "" and DriverConfig().reject_above == 1e9   # the documented default
    d.compose(MotorLaw(current=np.array([1.0, 1.0])), np.array([math.inf, 0.0]), 1e-3)
    assert d.last_reject_reason == "feedforward.current has a non-finite value [inf, 0.0]"
    d.compose(MotorLaw(current=np.array([1.0, 1.0]), gain=np.full((2, 8), 500.0), reference=np.zeros(8),
                       reference_rate=np.zeros(8)), None, 1e-3)
    assert d.last_reject_reason == "feedback.gain magnitude 500 exceeds reject_above=100"
    d.compose(MotorLaw(current=np.array([1.0, 1.0]), gain=np.zeros((2, 8)), reference=np.full(8, math.nan),
                       reference_rate=np.zeros(8)), None, 1e-3)
    assert d.last_reject_reason == f"feedback.reference has a non-finite value {[math.nan] * 8}"
    d.compose(MotorLaw(current=np.array([1.0, 1.0]), gain=np.zeros((2, 8)), reference=np.zeros(8),
                       reference_rate=np.full(8, 1e3)), None, 1e-3)
    assert d.last_reject_reason.startswith("feedback.reference_rate magnitude 1000 exceeds")
    d.compose(MotorLaw(current=np.array([200.0, 0.0])), None, 1e-3)
    assert d.last_reject_reason.startswith("feedback.current magnitude 200 exceeds")
    assert d.counters["rejected"] == 5


def test_feedforward_alone_and_no_input_at_all_give_their_sum():
    d = CurrentDriver(DriverConfig())
    assert np.array_equal(d.compose(None, np.array([0.5, -1.0]), 1e-3).current, [0.5, -1.0])
    assert np.array_equal(d.compose(None, None, 1e-3).current, [0.0, 0.0])


def test_zero_on_reject_ignores_the_last_good_command():
    d = CurrentDriver(DriverConfig(on_reject="zero"))
    d.compose(MotorLaw(current=np.array([3.0, 4.0])), None, 1e-3)
    bad = d.compose(MotorLaw(current=np.array([math.nan, 4.0])), None, 1e-3)
    assert np.array_equal(bad.current, [0.0, 0.0])


def test_slew_limit_acts_both_ways():
    d = CurrentDriver(DriverConfig(slew_rate=1000.0))
    d.compose(MotorLaw(current=np.array([0.0, 0.0])), None, 1e-3)
    up = d.compose(MotorLaw(current=np.array([10.0, -10.0])), None, 1e-3)
    assert np.array_equal(up.current, [1.0, -1.0]) and d.counters["slew_limited"] == 1


def test_with_no_magnitude_bound_a_non_finite_command_is_still_rejected():
    d = CurrentDriver(DriverConfig(reject_above=math.inf))
    d.compose(MotorLaw(current=np.array([1e12, 0.0])), None, 1e-3)      # any finite size passes
    assert d.counters["rejected"] == 0
    d.compose(MotorLaw(current=np.array([math.inf, 0.0])), None, 1e-3)
    assert d.counters["rejected"] == 1 and "non-finite" in d.last_reject_reason


def test_each_motor_saturates_at_its_own_limit_under_the_common_one():
    d = CurrentDriver(DriverConfig(n_motors=3, current_limit=8.0, motor_current_limit=np.array([2.0, math.inf, 20.0])))
    law = d.compose(MotorLaw(current=np.array([5.0, -9.0, 7.0])), None, 1e-3)
    assert law.current.tolist() == [2.0, -8.0, 7.0]          # min(8, 2); min(8, inf); 7 < min(8, 20)
    assert law.current_limit == 8.0 and d.counters["saturated"] == 1
    within = d.compose(MotorLaw(current=np.array([-2.0, 8.0, -8.0])), None, 1e-3)
    assert within.current.tolist() == [-2.0, 8.0, -8.0] and d.counters["saturated"] == 1   # at a limit: not over


def test_per_motor_limits_alone_act_without_a_common_one():
    d = CurrentDriver(DriverConfig(n_motors=2, motor_current_limit=np.array([1.5, math.inf])))
    law = d.compose(MotorLaw(current=np.array([-3.0, 1e5])), None, 1e-3)
    assert law.current.tolist() == [-1.5, 1e5] and law.current_limit == math.inf and d.counters["saturated"] == 1


def test_the_drivers_configuration_gives_per_motor_limits_only_when_given():
    from arm_common.parameters import validate
    from arm_motor_drive.driver import driver_from_config
    from arm_motor_drive.parameters import DRIVER_PARAMETERS
    c = validate(DRIVER_PARAMETERS, {"motors": "a,b", "current_limit": 4.0, "slew_rate": 10.0,
                                     "reject_above": 1e3, "on_reject": "zero"})
    plain = driver_from_config(c).config
    assert (plain.n_motors, plain.current_limit, plain.motor_current_limit) == (2, 4.0, None)
    assert (plain.slew_rate, plain.reject_above, plain.on_reject) == (10.0, 1e3, "zero")
    own = driver_from_config({**c, "motor_current_limit": [1.0, 6.0]}).config
    assert own.motor_current_limit.tolist() == [1.0, 6.0] and own.current_limit == 4.0


def test_a_command_of_exactly_reject_above_is_accepted():
    d = CurrentDriver(DriverConfig(reject_above=100.0))
    law = d.compose(MotorLaw(current=np.array([100.0, -100.0])), None, 1e-3)
    assert law.current.tolist() == [100.0, -100.0] and d.counters["rejected"] == 0
