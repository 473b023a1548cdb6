"""The real-time mode's bookkeeping (arm_sim.realtime), without ROS."""
import math

from arm_sim.realtime import LoopTiming, latency_class


def test_latency_classes_follow_the_fraction_of_the_period():
    Ts = 0.001
    assert [latency_class(v, Ts) for v in (0.0001, 0.0002, 0.00021, 0.001, 0.0011)] == \
        ["on_time", "on_time", "late", "late", "too_late"]


def test_a_command_counts_once_and_only_for_a_published_step():
    timing = LoopTiming(0.01)
    timing.state_published(0, 100.0)
    assert timing.command_arrived(0, 100.001, current_step=0)        # 1 ms: on time, in time
    assert not timing.command_arrived(0, 100.002, current_step=0)    # a second copy: ignored
    assert not timing.command_arrived(5, 100.003, current_step=0)    # a step never published
    timing.state_published(1, 100.01)
    assert not timing.command_arrived(1, 100.025, current_step=2)    # 15 ms, after its tick
    latency, lateness, period = timing.tick(2, 100.03, 100.0295, held=True)
    assert math.isnan(latency) and abs(lateness - 0.0005) < 1e-12 and math.isnan(period)
    s = timing.summary(steps=3)
    assert (s["rt_on_time"], s["rt_late"], s["rt_too_late"], s["rt_missed_tick"], s["rt_held"], s["rt_lost"]) == \
        (1, 0, 1, 1, 1, 1)
