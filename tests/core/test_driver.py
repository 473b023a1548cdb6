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
