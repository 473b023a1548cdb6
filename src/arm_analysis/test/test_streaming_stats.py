"""Statistics gathered stretch by stretch (arm_analysis.streaming_stats) against the same over the whole run at
once (numpy over the concatenation, the oracle), however the run is cut; and the rows a plot keeps against a
brute-force search of each bin's extremes."""
import numpy as np
import pytest

from arm_analysis.streaming_stats import PeakRms, WindowExtremes, decimation_rows


def cuts(n, rng, parts):
    edges = np.sort(rng.choice(np.arange(1, n), size=parts - 1, replace=False))
    return np.split(np.arange(n), edges)


@pytest.mark.parametrize("seed", range(5))
def test_the_window_extremes_are_the_whole_runs_however_it_is_cut(seed):
    rng = np.random.default_rng(seed)
    t = np.arange(500) * 0.1
    e = rng.normal(size=(500, 3))
    e[120, 1] = e[300, 1] = 9.0        # a tie: the first in time wins, as argmax over the whole run
    e[310, 1] = -9.0
    window = (10.0, 40.0)
    inside = (t >= 10.0 - 1e-9) & (t <= 40.0 + 1e-9)
    ew = e[inside]
    expected = ew[np.argmax(np.abs(ew), axis=0), np.arange(3)]
    gathered = WindowExtremes(window)
    for rows in cuts(500, rng, 7):
        gathered.add(t[rows], e[rows])
    assert np.array_equal(gathered.signed, expected) and gathered.samples == int(inside.sum())
    assert gathered.signed[1] == 9.0


def test_a_window_edge_is_in_it_and_no_sample_leaves_it_empty():
    w = WindowExtremes((1.0, 2.0))
    w.add(np.array([0.5, 0.9]), np.array([[5.0], [6.0]]))
    assert w.signed is None and w.samples == 0
    w.add(np.array([1.0 - 5e-10, 2.0 + 5e-10, 2.1]), np.array([[-3.0], [2.0], [100.0]]))
    assert w.signed.tolist() == [-3.0] and w.samples == 2


def test_the_edges_slack_is_a_nanosecond_each_side():
    edges = WindowExtremes((1.0, 2.0))
    edges.add(np.array([1.0 - 1e-9, 2.0 + 1e-9]), np.array([[1.0], [-1.5]]))   # on the slack's edge: in
    assert edges.samples == 2 and edges.signed.tolist() == [-1.5]
    past = WindowExtremes((1.0, 2.0))
    past.add(np.array([1.0 - 1.5e-9, 1.5, 2.0 + 1.5e-9]), np.array([[50.0], [1.0], [-60.0]]))   # past it: out
    assert past.samples == 1 and past.signed.tolist() == [1.0]


def test_of_equal_magnitudes_the_first_in_time_wins_across_stretches():
    w = WindowExtremes((0.0, 10.0))
    w.add(np.array([1.0, 2.0]), np.array([[9.0], [1.0]]))
    w.add(np.array([3.0, 4.0]), np.array([[-9.0], [2.0]]))
    assert w.signed.tolist() == [9.0]


def test_a_later_larger_value_replaces_an_earlier_one_of_either_sign():
    w = WindowExtremes((0.0, 10.0))
    w.add(np.array([1.0]), np.array([[2.0, -2.0]]))
    w.add(np.array([2.0]), np.array([[-3.0, 1.0]]))
    assert w.signed.tolist() == [-3.0, -2.0]


@pytest.mark.parametrize("seed", range(3))
def test_peaks_and_rms_are_the_whole_runs(seed):
    rng = np.random.default_rng(seed)
    e = rng.normal(size=(1000, 4)) * np.array([1.0, 10.0, 0.1, 3.0])
    gathered = PeakRms()
    for rows in cuts(1000, rng, 6):
        gathered.add(e[rows])
    gathered.add(e[:0])                                                  # an empty stretch changes nothing
    assert np.array_equal(gathered.peak, np.max(np.abs(e), axis=0))
    assert gathered.rms() == pytest.approx(np.sqrt(np.mean(e ** 2, axis=0)), rel=1e-14)
    assert gathered.count == 1000 and np.array_equal(gathered.last, e[-1])
    one = PeakRms()
    one.add(e)
    assert np.array_equal(one.rms(), np.sqrt(np.mean(e ** 2, axis=0)))   # one stretch: to the last digit
    assert np.isnan(PeakRms().rms()).all()
    assert (PeakRms().peak, PeakRms().squares, PeakRms().last) == (None, None, None)


def brute_rows(values, bins):
    keep = {0, len(values) - 1}
    for rows in np.array_split(np.arange(len(values)), bins):
        for c in range(values.shape[1]):
            column = values[rows, c]
            finite = [i for i in range(len(rows)) if not np.isnan(column[i])]
            if finite:
                keep.add(int(rows[min(finite, key=lambda i: (column[i], i))]))
                keep.add(int(rows[min(finite, key=lambda i: (-column[i], i))]))
            else:
                keep.add(int(rows[0]))
    return sorted(keep)


@pytest.mark.parametrize("n, bins", [(1000, 10), (97, 7), (5000, 100)])
def test_the_rows_a_plot_keeps_are_each_bins_extremes(n, bins):
    rng = np.random.default_rng(n)
    values = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    values[3:9, 2] = np.nan
    values[: n // bins, 1] = np.nan                  # a whole bin of NaN in one column
    rows = decimation_rows(values, bins)
    assert rows.tolist() == brute_rows(values, bins)
    assert len(rows) <= 2 + 2 * 3 * bins


def test_a_short_curve_is_kept_whole():
    values = np.arange(20.0).reshape(10, 2)
    assert decimation_rows(values, 5).tolist() == list(range(10))
    assert decimation_rows(np.zeros((10, 1)), 5).tolist() == list(range(10))     # two rows a bin: all kept
    assert decimation_rows(values[:0], 5).tolist() == []
    # flat: a bin's extremes are its first row (runs of 3, 2, 2, 2, 2 rows), and the last row
    assert decimation_rows(np.zeros((11, 1)), 5).tolist() == [0, 3, 5, 7, 9, 10]
