"""The cost of a real-time run (arm_analysis.loop_timing): a /arm/loop_timing series labelled as the sim labels it
(arm_sim.realtime_timing), with values whose figures are worked out here by hand."""
import math

import numpy as np
import pytest

from arm_analysis.loop_timing import CLASSES, loop_trace, markdown, timing_report
from arm_analysis.recording import NotAnalysable, Series
from arm_sim.realtime_timing import LOOP_TIMING_NAMES

TS = 1e-3
# Five steps: latencies 0.1, 0.2, 0.3, 0.4 ms and one that never came; periods about Ts.
LATENCY = [1e-4, 2e-4, 3e-4, 4e-4, math.nan]
TICK_LATE = [0.0, 1e-5, 2e-5, 3e-5, 4e-5]
PERIOD = [math.nan, 0.9e-3, 1.0e-3, 1.1e-3, 1.2e-3]
HELD = [0.0, 0.0, 1.0, 0.0, 1.0]
STATUS = {"name": "sim", "message": "", "values": {"rt_on_time": "3", "rt_late": "1", "rt_too_late": "0",
                                                   "rt_lost": "1"}}


def series(names=("held", "period_s", "latency_s", "tick_late_s", "other")):
    """The labelled entries in effort, in any order (the trace takes them by name)."""
    columns = {"latency_s": LATENCY, "tick_late_s": TICK_LATE, "period_s": PERIOD, "held": HELD, "other": [7.0] * 5}
    effort = np.column_stack([columns[n] for n in names])
    return Series("/arm/loop_timing", np.arange(1, 6, dtype=np.int64) * 1_000_000, tuple(names), {"effort": effort})


def test_the_trace_takes_the_sims_labels_by_name():
    assert set(LOOP_TIMING_NAMES) <= set(series().names)
    trace = loop_trace(series())
    np.testing.assert_array_equal(trace.t, [0.001, 0.002, 0.003, 0.004, 0.005])
    np.testing.assert_array_equal(trace.latency_s, LATENCY)
    np.testing.assert_array_equal(trace.tick_late_s, TICK_LATE)
    np.testing.assert_array_equal(trace.period_s, PERIOD)
    assert trace.held.tolist() == [False, False, True, False, True]
    assert loop_trace(Series("/arm/loop_timing", np.zeros(0, np.int64), (), {"effort": np.zeros((0, 0))})) is None
    with pytest.raises(NotAnalysable, match="held"):
        loop_trace(series(names=("latency_s", "tick_late_s", "period_s")))


def test_the_report_counts_classes_and_spreads_by_hand():
    report = timing_report(loop_trace(series()), TS, [{"name": "sim", "values": {"rt_on_time": "9"}}, STATUS])
    assert report["Ts"] == TS and report["steps"] == 5 and report["held_steps"] == 2
    assert report["counts"] == {"on_time": 3, "late": 1, "too_late": 0, "lost": 1}     # the last status counts
    assert report["fractions"] == {"on_time": 0.6, "late": 0.2, "too_late": 0.0, "lost": 0.2}
    # Latencies that came: 0.1..0.4 ms; linear percentiles: the median between 0.2 and 0.3, p99 at 0.397.
    assert report["latency_s"] == pytest.approx({"median": 2.5e-4, "p99": 3.97e-4, "max": 4e-4})
    # Periods that were measured: 0.9, 1.0, 1.1, 1.2 ms: mean 1.05 ms, std √0.0125 ms (deviations ±0.05, ±0.15).
    assert report["period_s"] == pytest.approx({"mean": 1.05e-3, "std": math.sqrt(0.0125) * 1e-3,
                                                "min": 0.9e-3, "max": 1.2e-3})
    assert report["tick_late_s"] == pytest.approx({"p99": 3.96e-5, "max": 4e-5})
    # |period − Ts|: 0.1, 0, 0.1, 0.2 ms
    assert report["period_deviation_s"] == pytest.approx({"p99": 0.197e-3, "max": 0.2e-3})
    assert report["realtime_factor"] == pytest.approx(TS / 1.05e-3)


def test_without_the_sims_counts_or_any_measure_the_figures_are_zero_or_nan():
    empty = loop_trace(Series("/arm/loop_timing", np.array([1], np.int64), LOOP_TIMING_NAMES,
                              {"effort": np.array([[math.nan, 0.0, math.nan, 0.0]])}))
    report = timing_report(empty, TS, [])
    assert report["counts"] == dict.fromkeys(CLASSES, 0) and report["held_steps"] == 0
    assert all(math.isnan(v) for v in report["latency_s"].values())
    assert all(math.isnan(v) for v in report["period_s"].values()) and math.isnan(report["realtime_factor"])
    assert report["tick_late_s"] == {"p99": 0.0, "max": 0.0}
    trace = loop_trace(series())
    trace.t = trace.t[:0]
    assert all(math.isnan(v) for v in timing_report(trace, TS, [STATUS])["fractions"].values())


def test_the_paragraph_says_each_figure_in_its_unit():
    text = markdown(timing_report(loop_trace(series()), TS, [STATUS]))
    classes, blank, pace = text.split("\n")
    assert blank == ""
    assert classes == ("Real-time loop (Ts = 0.001 s, 5 steps): commands on time (≤ 0.2·Ts) 3 (60.0 %), late (≤ Ts) "
                       "1 (20.0 %), too late (> Ts) 0 (0.0 %), lost 1; 2 steps ran on the previous command.")
    assert pace == ("Latency median 0.250 ms, p99 0.397 ms, max 0.400 ms. Step period mean 1.0500 ms, jitter (std) "
                    "0.1118 ms, range 0.900–1.200 ms; tick lateness p99 0.040 ms; simulated time ran at 0.952× the "
                    "wall clock.")


def test_quantiles_are_numpys_percentiles_within_half_a_bin():
    from arm_analysis.loop_timing import Quantiles
    rng = np.random.default_rng(5)
    values = np.concatenate([rng.exponential(2e-4, 5000), [math.nan, 3e-3]])
    q = Quantiles()
    for part in np.array_split(values, 7):
        q.add(part)
    finite = values[np.isfinite(values)]
    assert q.n == len(finite) and q.max == finite.max() and q.min == finite.min()
    for p in (0, 1, 50, 90, 99, 99.9):
        assert abs(q.percentile(p) - np.percentile(finite, p)) <= Quantiles.BIN_S / 2, p
    assert q.percentile(100) == finite.max()
    assert math.isnan(Quantiles().percentile(50))


def test_quantiles_beyond_the_range_give_the_maximum_and_below_zero_the_minimum():
    from arm_analysis.loop_timing import Quantiles
    q = Quantiles()
    q.add(np.array([-2e-6, 1e-3, 0.5, 0.7]))
    assert q.percentile(0) == -2e-6 and q.percentile(100) == 0.7
    assert q.percentile(99) == 0.7                     # its order statistics are past RANGE_S: the maximum
    assert q.percentile(100 / 3) == pytest.approx(1e-3, abs=Quantiles.BIN_S / 2)


def test_totals_over_parts_are_the_whole_traces_report():
    from arm_analysis.loop_timing import LoopTotals, Quantiles
    trace = loop_trace(series())
    whole = timing_report(trace, TS, [STATUS])
    totals = LoopTotals(TS)
    for rows in ([0, 1], [2], [3, 4]):
        totals.add(type(trace)(trace.t[rows], trace.latency_s[rows], trace.tick_late_s[rows], trace.period_s[rows],
                               trace.held[rows]))
    parts = totals.report([STATUS])
    assert parts.pop("percentile_bin_s") == Quantiles.BIN_S
    assert {k: parts[k] for k in ("Ts", "steps", "counts", "fractions", "held_steps")} == {
        k: whole[k] for k in ("Ts", "steps", "counts", "fractions", "held_steps")}
    assert parts["period_s"] == pytest.approx(whole["period_s"], rel=1e-9)
    assert parts["realtime_factor"] == pytest.approx(whole["realtime_factor"], rel=1e-12)
    for group in ("latency_s", "tick_late_s", "period_deviation_s"):
        assert parts[group] == pytest.approx(whole[group], abs=Quantiles.BIN_S / 2), group
    empty = LoopTotals(TS).report([])
    assert empty["steps"] == 0 and math.isnan(empty["realtime_factor"]) and math.isnan(empty["period_s"]["min"])


def test_quantiles_are_exact_at_the_extremes_and_a_bins_centre_between():
    from arm_analysis.loop_timing import Quantiles
    assert (Quantiles.BIN_S, Quantiles.RANGE_S) == (1e-7, 0.1)    # the resolution the docs and reports state
    two = Quantiles()
    two.add(np.array([1e-3, 1.00008e-3]))          # the greater in the upper half of its bin: exact all the same
    assert two.percentile(50) == pytest.approx((1e-3 + 1.00008e-3) / 2, rel=1e-15)
    three = Quantiles()
    three.add(np.array([2e-3, 1.00008e-3, 1e-3]))
    assert three.percentile(50) == pytest.approx(1.00005e-3, rel=1e-12)      # its bin's centre, within 0.05 µs
    tiny = Quantiles()
    tiny.add(np.array([0.0, 0.0, 0.0, 5e-8, 1e-3]))
    assert tiny.percentile(50) == pytest.approx(5e-8, abs=1e-15)             # bin 0's centre (0.05 µs)
    with pytest.raises(ValueError, match=r"^q = 101 is invalid: allowed 0 to 100$"):
        tiny.percentile(101)
    with pytest.raises(ValueError, match=r"^q = -1 is invalid: allowed 0 to 100$"):
        tiny.percentile(-1)
