"""The real-time command slot and held law (arm_sim.realtime_timing.RealtimeLoop), without ROS."""
import math

import numpy as np

from arm_common.motor_law import MotorLaw
from arm_sim.realtime_timing import LOOP_TIMING_NAMES, RealtimeLoop

TS = 0.01


def test_before_any_command_a_tick_holds_zero_current():
    rt = RealtimeLoop(TS, n_motors=2)
    law, flagged, timing = rt.tick(0, wall=1.0, deadline=1.0)
    assert np.array_equal(law.current, [0.0, 0.0]) and flagged == ()
    assert len(timing) == len(LOOP_TIMING_NAMES) and timing[3] == 1.0 and math.isnan(timing[0])


def test_the_first_command_in_time_is_applied_at_its_tick_with_its_flags():
    rt = RealtimeLoop(TS, n_motors=1)
    rt.timing.state_published(0, 100.0)
    first = MotorLaw(current=np.array([1.0]))
    assert rt.command(0, first, ("lqr_pid",), wall=100.001, current_step=0)
    assert not rt.command(0, MotorLaw(current=np.array([9.0])), (), wall=100.002, current_step=0)   # a copy
    law, flagged, timing = rt.tick(0, wall=100.01, deadline=100.01)
    assert law is first and flagged == ("lqr_pid",)
    assert abs(timing[0] - 0.001) < 1e-12 and timing[1] == 0.0 and timing[3] == 0.0


def test_a_command_after_its_tick_is_not_applied_and_the_last_law_goes_on():
    rt = RealtimeLoop(TS, n_motors=1)
    rt.timing.state_published(0, 0.0)
    rt.command(0, MotorLaw(current=np.array([2.0])), (), wall=0.001, current_step=0)
    rt.tick(0, wall=0.01, deadline=0.01)
    rt.timing.state_published(1, 0.01)
    assert not rt.command(1, MotorLaw(current=np.array([5.0])), (), wall=0.025, current_step=2)   # too late
    law, _, timing = rt.tick(1, wall=0.02, deadline=0.02)
    assert np.array_equal(law.current, [2.0]) and timing[3] == 1.0


def test_a_held_policy_law_moves_its_reference_on_by_its_rate():
    rt = RealtimeLoop(TS, n_motors=1)
    rt.timing.state_published(0, 0.0)
    law = MotorLaw(current=np.array([0.0]), gain=np.array([[1.0, 0.0]]), reference=np.array([1.0, 2.0]),
                   reference_rate=np.array([2.0, 0.5]))
    rt.command(0, law, (), wall=0.001, current_step=0)
    rt.tick(0, wall=0.01, deadline=0.01)
    held, _, _ = rt.tick(1, wall=0.02, deadline=0.02)
    held_again, _, _ = rt.tick(2, wall=0.03, deadline=0.03)
    assert np.allclose(held.reference, [1.0 + 2.0 * TS, 2.0 + 0.5 * TS], rtol=0, atol=1e-15)
    assert np.allclose(held_again.reference, [1.0 + 4.0 * TS, 2.0 + 1.0 * TS], rtol=0, atol=1e-15)
    assert np.array_equal(held.gain, law.gain)
