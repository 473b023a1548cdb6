"""The real-time mode's bookkeeping (arm_sim.realtime_timing), without ROS."""
import math

from arm_sim.realtime_timing import LoopTiming, latency_class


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


def test_the_topic_names_its_four_values_and_late_starts_at_a_fifth_of_the_period():
    from arm_sim import realtime_timing
    assert realtime_timing.LOOP_TIMING_NAMES == ("latency_s", "tick_late_s", "period_s", "held")
    assert realtime_timing.LATE_FRACTION == 0.2


def test_the_period_is_the_time_between_two_ticks_and_the_lateness_after_the_deadline():
    timing = LoopTiming(0.01)
    timing.state_published(0, 5.0)
    assert timing.command_arrived(0, 5.004, current_step=0)
    latency, lateness, period = timing.tick(0, 5.0102, 5.01, held=False)
    assert abs(latency - 0.004) < 1e-12 and abs(lateness - 0.0002) < 1e-12 and math.isnan(period)
    latency, lateness, period = timing.tick(1, 5.0199, 5.02, held=True)
    assert math.isnan(latency) and abs(lateness + 0.0001) < 1e-12 and abs(period - 0.0097) < 1e-12
    assert timing.counts == {"on_time": 0, "late": 1, "too_late": 0, "held": 1, "missed_tick": 0}


def test_the_summary_gives_the_latencys_median_99th_percentile_and_largest():
    timing = LoopTiming(10.0)                             # every latency on time
    for step in range(200):                               # latencies 1, 2, …, 200 ms, in no order
        k = (step * 37) % 200
        timing.state_published(k, 10.0 * k)
        timing.command_arrived(k, 10.0 * k + (k + 1) * 1e-3, current_step=k)
    s = timing.summary(steps=202)
    assert s["rt_lost"] == 2 and s["rt_on_time"] == 200 and s["rt_missed_tick"] == 0
    assert (s["rt_latency_median_s"], s["rt_latency_p99_s"], s["rt_latency_max_s"]) == ("0.101", "0.199", "0.2")
    assert list(s) == ["rt_on_time", "rt_late", "rt_too_late", "rt_held", "rt_missed_tick", "rt_lost",
                       "rt_latency_median_s", "rt_latency_p99_s", "rt_latency_max_s"]


def test_one_latency_is_its_own_median_percentile_and_largest_and_none_gives_no_figures():
    timing = LoopTiming(0.01)
    timing.state_published(0, 0.0)
    timing.command_arrived(0, 0.0025, current_step=0)
    s = timing.summary(steps=1)
    assert (s["rt_latency_median_s"], s["rt_latency_p99_s"], s["rt_latency_max_s"]) == ("0.0025",) * 3
    assert s["rt_late"] == 1 and s["rt_lost"] == 0
    assert "rt_latency_median_s" not in LoopTiming(0.01).summary(steps=3)


def test_every_held_tick_and_every_missed_one_counts():
    timing = LoopTiming(0.01)
    for step in range(3):
        timing.state_published(step, step * 0.01)
        assert not timing.command_arrived(step, step * 0.01 + 0.001, current_step=step + 1)   # after its tick
        timing.tick(step, step * 0.01 + 0.01, step * 0.01 + 0.01, held=True)
    assert timing.counts["missed_tick"] == 3 and timing.counts["held"] == 3 and timing.counts["on_time"] == 3


def test_the_99th_percentile_of_two_latencies_is_the_larger():
    timing = LoopTiming(1.0)
    for step, latency in ((0, 0.002), (1, 0.001)):
        timing.state_published(step, 0.0)
        timing.command_arrived(step, latency, current_step=step)
    s = timing.summary(steps=2)
    assert (s["rt_latency_median_s"], s["rt_latency_p99_s"], s["rt_latency_max_s"]) == ("0.002", "0.002", "0.002")
