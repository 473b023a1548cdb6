"""The real-time figures `arm bench` reports (arm_bringup.bench, arm_analysis.loop_timing), without ROS."""
import numpy as np
import pytest

from arm_analysis.loop_timing import LoopTrace, timing_report
from arm_bringup.bench import realtime_figures


def test_the_bench_reports_counts_the_mean_period_and_the_tick_jitter_p99():
    Ts = 1e-3
    period = np.full(200, Ts)
    period[0] = np.nan                       # the first tick has no period
    period[1:3] = Ts + 4e-4                  # two late ticks: 1 % of the periods stray by 0.4 ms
    trace = LoopTrace(t=np.arange(200) * Ts, latency_s=np.full(200, 1e-4), tick_late_s=np.zeros(200),
                      period_s=period, held=np.zeros(200, bool))
    status = {"name": "sim", "values": {"rt_on_time": "197", "rt_late": "2", "rt_too_late": "1", "rt_lost": "0"}}
    timing = timing_report(trace, Ts, [status])
    figures = realtime_figures(timing)
    assert {k: figures[k] for k in ("Ts", "steps", "on_time", "late", "too_late", "lost")} == \
        {"Ts": Ts, "steps": 200, "on_time": 197, "late": 2, "too_late": 1, "lost": 0}
    assert figures["period_mean_ms"] == pytest.approx(1e3 * np.nanmean(period))
    assert figures["jitter_p99_ms"] == pytest.approx(1e3 * np.percentile(np.abs(period[1:] - Ts), 99))
    assert 0.0 < figures["jitter_p99_ms"] <= 0.4 + 1e-9
