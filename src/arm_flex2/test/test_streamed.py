"""flex2's report of a long recording read stretch by stretch (arm_flex2.streamed) against its report of the same
recording loaded whole (arm_flex2.analysis.analyse, the oracle): the window's errors, the peaks and the currents
to the last digit, the RMS within the rounding of its sums; the plots' rows a subset of the run's; a recording of
one stretch analysed whole, unchanged."""
import numpy as np
import pytest

pytest.importorskip("mcap")

from arm_analysis import load  # noqa: E402
from arm_analysis.recording_chunks import chunks  # noqa: E402
from arm_analysis.report_writer import dumps  # noqa: E402
from arm_flex2 import streamed  # noqa: E402
from arm_flex2.analysis import analyse, from_recording  # noqa: E402
from known_bags import write_bag, write_long_flex2_bag  # noqa: E402


@pytest.fixture(scope="module")
def long_bag(tmp_path_factory):
    return write_long_flex2_bag(tmp_path_factory.mktemp("long") / "run")[0]


@pytest.mark.parametrize("window", [None, (15.0, 130.0), (100.0, 149.0), (0.0, 200.0)])
def test_a_long_runs_report_is_the_whole_runs(long_bag, window):
    whole = analyse(from_recording(load(long_bag)), window)
    report, plotted = streamed.analyse_long(long_bag, window)
    assert len(list(chunks(long_bag, streamed.CHUNK_S))) == 6      # 0-30, ..., 120-150, and the step at 150 s
    assert report["errors"] == whole["errors"] and report["window"] == whole["window"]
    assert report["currents"] == whole["currents"]
    assert report["whole_run"]["peak_abs"] == whole["whole_run"]["peak_abs"]
    for name, rms in whole["whole_run"]["rms"].items():
        assert report["whole_run"]["rms"][name] == pytest.approx(rms, rel=1e-13)
    same = {k: v for k, v in whole.items() if k not in ("errors", "currents", "whole_run")}
    assert dumps({k: report[k] for k in same}) == dumps(same)   # samples, steps, counts, the description (NaN too)
    assert report["samples"] == 751 and report["counts"]["duplicate_states"] == 1


def test_the_plots_draw_a_subset_of_the_runs_rows_with_every_extreme(long_bag):
    rec = from_recording(load(long_bag))
    _, plotted = streamed.analyse_long(long_bag)
    rows = np.searchsorted(rec.t, plotted.t)
    assert np.array_equal(rec.t[rows], plotted.t) and np.array_equal(rec.x[rows], plotted.x)
    assert np.array_equal(rec.x_ref[rows], plotted.x_ref) and np.all(np.diff(plotted.t) > 0)
    for c in range(8):                                  # the whole run's extremes are drawn
        assert rec.errors[:, c].max() in plotted.errors[:, c] and rec.errors[:, c].min() in plotted.errors[:, c]


def test_a_run_that_ends_before_its_window_is_analysed_over_its_last_quarter(long_bag):
    whole = analyse(from_recording(load(long_bag)), (500.0, 600.0))
    report, _ = streamed.analyse_long(long_bag, (500.0, 600.0))
    assert report["window"] == whole["window"] == [112.5, 150.0] and report["window_note"] == whole["window_note"]
    assert report["errors"] == whole["errors"]


def test_a_recording_of_one_stretch_is_analysed_whole(tmp_path):
    path = write_bag(tmp_path / "run")
    whole = analyse(from_recording(load(path)))
    report, plotted = streamed.analyse_long(path)
    assert dumps(report) == dumps(whole) and len(plotted.t) == whole["samples"]


@pytest.fixture(scope="module")
def long_drive_bag(tmp_path_factory):
    return write_long_flex2_bag(tmp_path_factory.mktemp("long_drive") / "run", drive=True, loop=True)[0]


def test_a_long_runs_drive_and_loop_figures_are_the_whole_runs(long_drive_bag):
    from arm_analysis.loop_timing import Quantiles
    whole = analyse(from_recording(load(long_drive_bag)))
    report, plotted = streamed.analyse_long(long_drive_bag)
    drive, whole_drive = report["drive"], whole["drive"]
    assert drive["steps"] == whole_drive["steps"] == 750          # every step the plant ran, none at the joins
    for key in ("tracking_error_max_A", "peak_voltage_V", "peak_power_W", "motors", "ideal"):
        assert drive[key] == whole_drive[key]
    for key in ("tracking_error_rms_A", "voltage_saturated_s", "current_limited_s", "energy_drawn_J",
                "energy_regenerated_J", "copper_loss_J"):
        assert drive[key] == pytest.approx(whole_drive[key], rel=1e-12)
    assert 0 < drive["current_limited_s"][0] < 150.0              # the 60 A limit is met now and then
    loop, whole_loop = report["realtime"], whole["realtime"]
    assert loop["percentile_bin_s"] == Quantiles.BIN_S and "percentile_bin_s" not in whole_loop
    for key in ("steps", "held_steps", "counts", "lockstep"):
        assert loop[key] == whole_loop[key]
    for group in ("latency_s", "tick_late_s", "period_deviation_s"):
        for stat, value in whole_loop[group].items():
            assert abs(loop[group][stat] - value) <= Quantiles.BIN_S / 2, (group, stat)
    assert loop["period_s"] == pytest.approx(whole_loop["period_s"], rel=1e-9)
    # The drive's figure draws every stretch's rows, the extremes among them.
    rec = from_recording(load(long_drive_bag))
    assert set(plotted.drive.t) <= set(rec.drive.t) and plotted.drive.t[-1] == rec.drive.t[-1]
    assert plotted.drive.values["v_mean"].max() == rec.drive.values["v_mean"].max()


def test_the_runs_own_window_is_the_one_gathered(tmp_path):
    path = write_long_flex2_bag(tmp_path / "run", seed=5)[0]   # three columns' extremes outside [15, 130] s
    report, _ = streamed.analyse_long(path)
    assert report["window"] == [15.0, 130.0]
    over_the_run = analyse(from_recording(load(path)), (0.0, 150.0))
    assert report["errors"] == analyse(from_recording(load(path)), (15.0, 130.0))["errors"]
    assert report["errors"] != over_the_run["errors"]      # the run's extremes outside its window are left out


def test_the_published_values_are_set_beside_a_long_runs_window(long_bag):
    from arm_flex2.analysis import compare
    published = {"e1": 0.5, "e3": -0.25}
    report, _ = streamed.analyse_long(long_bag, None, lambda run_info: published)
    assert report["published"] == compare(report["errors"], published)
    ended, _ = streamed.analyse_long(long_bag, (500.0, 600.0), lambda run_info: published)
    assert "published" not in ended                          # the run ended before the window: nothing to compare


def test_a_window_without_samples_is_refused_with_its_bounds(long_bag):
    from arm_analysis.recording import NotAnalysable
    with pytest.raises(NotAnalysable, match=r"^.*/run: no samples in the window \[100\.01, 100\.02\] s$"):
        streamed.analyse_long(long_bag, (100.01, 100.02))


def test_the_plots_keep_fifty_runs_a_stretch_with_the_angles_extremes(long_bag):
    assert streamed.PLOT_BINS == 50                          # the resolution docs/running.md states
    rec = from_recording(load(long_bag))
    _, plotted = streamed.analyse_long(long_bag)
    for c in (0, 2, 4, 6):
        assert rec.x[:, c].max() in plotted.x[:, c] and rec.x[:, c].min() in plotted.x[:, c]
    assert plotted.duplicates == 1 and not plotted.truncated


def test_a_drive_run_of_one_stretch_counts_the_steps_the_plant_ran(tmp_path):
    path = write_long_flex2_bag(tmp_path / "run", n=50, drive=True)[0]     # 9.8 s: one stretch
    report, plotted = streamed.analyse_long(path)
    assert report["drive"]["steps"] == 49 and len(plotted.drive.t) == 49   # not the answer to the final state


def test_a_run_without_a_window_of_its_own_is_analysed_over_all_of_it(tmp_path):
    path = write_long_flex2_bag(tmp_path / "run", window=False)[0]
    whole = analyse(from_recording(load(path)))
    report, _ = streamed.analyse_long(path)
    assert report["window"] == whole["window"] == [0.0, 150.0] and report["errors"] == whole["errors"]


def test_few_bins_keep_each_stretchs_extremes_of_every_curve(long_bag, monkeypatch):
    monkeypatch.setattr(streamed, "PLOT_BINS", 2)
    rec = from_recording(load(long_bag))
    _, plotted = streamed.analyse_long(long_bag)
    assert len(plotted.t) < len(rec.t) / 3
    for part in chunks(long_bag, streamed.CHUNK_S):          # each stretch's extremes, not only the run's
        stretch = from_recording(part)
        inside = (plotted.t >= stretch.t[0]) & (plotted.t <= stretch.t[-1])
        for c in (0, 2, 4, 6):
            assert stretch.x[:, c].max() in plotted.x[inside, c] and stretch.x[:, c].min() in plotted.x[inside, c]
        for m in range(2):
            assert stretch.motor_torque[:, m].max() in plotted.motor_torque[inside, m]
