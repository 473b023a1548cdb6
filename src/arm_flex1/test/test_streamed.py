"""flex1's report of a long recording read stretch by stretch (arm_flex1.streamed) against its report of the same
recording loaded whole (arm_flex1.analysis.analyse, the oracle): the step metrics, the peaks and the final values
to the last digit, the RMS current within the rounding of its sums, the loop's percentiles within their bins;
the plot's rows a subset of the run's; a recording of one stretch analysed whole, unchanged."""
import math

import numpy as np
import pytest

pytest.importorskip("mcap")

from arm_analysis import load  # noqa: E402
from arm_analysis.loop_timing import Quantiles  # noqa: E402
from arm_analysis.recording_chunks import chunks  # noqa: E402
from arm_analysis.report_writer import dumps  # noqa: E402
from arm_common.errors import ArmError  # noqa: E402
from arm_flex1 import streamed  # noqa: E402
from arm_flex1.analysis import analyse, from_recording  # noqa: E402
from flex1_recordings import write_twin_bag  # noqa: E402

LONG = {"setpoint": 0.8, "duration": 62.0, "Ts": 0.02}


@pytest.fixture(scope="module")
def long_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("long") / "run"
    write_twin_bag(path, LONG, loop=True)
    return path


def whole_report(path, window=None):
    return analyse(from_recording(load(path)), window)


def equal_numbers(a, b):
    return a == b or (math.isnan(a) and math.isnan(b))


@pytest.mark.parametrize("window", [None, (0.5, 40.0), (29.97, 30.05), (31.0, 62.0)])
def test_a_long_runs_report_is_the_whole_runs(long_bag, window, monkeypatch):
    from arm_flex1 import analysis
    monkeypatch.setattr(analysis, "LONGEST_TWIN_S", 0.0)   # no twin: its step is compared once, below
    path = long_bag
    whole = whole_report(path, window)
    report, _ = streamed.analyse_long(path, window)
    assert streamed.CHUNK_S == 30.0 and len(list(chunks(path, streamed.CHUNK_S))) == 3
    assert report["window"] == whole["window"] and report["samples"] == whole["samples"]
    for key, value in whole["step"].items():
        if key == "rms_current_a":
            assert report["step"][key] == pytest.approx(value, rel=1e-12)
        else:
            assert equal_numbers(report["step"][key], value), key
    assert report["peak_twist_rad"] == whole["peak_twist_rad"]
    same = {k: v for k, v in whole.items() if k not in ("step", "peak_twist_rad", "realtime")}
    assert dumps({k: report[k] for k in same}) == dumps(same)
    timing, whole_timing = report["realtime"]["timing"], whole["realtime"]["timing"]
    assert timing["steps"] == whole_timing["steps"] == 3101 and timing["held_steps"] == whole_timing["held_steps"]
    for group in ("latency_s", "tick_late_s", "period_deviation_s"):
        assert timing[group] == pytest.approx(whole_timing[group], abs=Quantiles.BIN_S / 2), group
    assert report["realtime"]["lockstep_step"] is whole["realtime"]["lockstep_step"] is None


def test_a_long_real_time_run_is_set_beside_the_same_lockstep_twin(long_bag):
    report, _ = streamed.analyse_long(long_bag, (0.5, 40.0))
    whole = whole_report(long_bag, (0.5, 40.0))
    assert report["realtime"]["lockstep_step"]["rise_s"] > 0
    assert dumps(report["realtime"]["lockstep_step"]) == dumps(whole["realtime"]["lockstep_step"])


def test_the_step_is_taken_whole_run_and_a_window_past_the_end_is_refused(long_bag):
    path = long_bag
    report, _ = streamed.analyse_long(path)
    assert report["step"]["overshoot_pct"] > 0 and not math.isnan(report["step"]["settling_s"])
    assert report["window"] == [0.0, 62.0] and report["samples"] == 3101
    with pytest.raises(ArmError, match=r"fewer than two states in the window \[80\.0, 62\.0\] s"):
        streamed.analyse_long(path, (80.0, 90.0))


def test_the_plot_draws_a_subset_of_the_runs_rows_with_every_extreme(long_bag):
    path = long_bag
    run = from_recording(load(path))
    _, plotted = streamed.analyse_long(path)
    rows = np.searchsorted(run.t, plotted.t)
    assert np.array_equal(run.t[rows], plotted.t) and np.array_equal(run.q[rows], plotted.q)
    assert streamed.PLOT_BINS == 50 and len(plotted.t) < len(run.t) / 2 and plotted.t[-1] == run.t[-1]
    for c in range(2):
        assert run.q[:, c].max() in plotted.q[:, c] and run.q[:, c].min() in plotted.q[:, c]
    assert np.nanmax(run.current) in plotted.current


def test_the_plots_rows_keep_no_stretchs_recording(long_bag):
    gathered, last = streamed._gather(long_bag, (0.0, math.inf), 0.8, 0.02)
    assert len(gathered.rows) == 3 and all(row.rec is None for row in gathered.rows)   # their messages let go
    assert gathered.plotted(last).rec is last.rec


def test_a_recording_of_one_stretch_is_analysed_whole(tmp_path):
    write_twin_bag(tmp_path / "run")
    whole = whole_report(tmp_path / "run")
    report, plotted = streamed.analyse_long(tmp_path / "run")
    assert dumps(report) == dumps(whole) and len(plotted.t) == whole["samples"]
