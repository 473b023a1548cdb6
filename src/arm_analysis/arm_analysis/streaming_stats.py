"""Statistics of a long run gathered stretch by stretch (arm_analysis.recording_chunks), in memory of a few
numbers per column, and the rows a plot of it keeps.

- `WindowExtremes`: per column, the sample of largest |e| with t in [t0 − 1e-9, t1 + 1e-9] and its signed value
  (the published tables' statistic). The first such sample in time wins a tie, as numpy's argmax over the whole
  run picks it, so the result is the whole run's exactly, however the run is cut.
- `PeakRms`: per column, max |e| (exact) and √(Σ e² / n), the sums added stretch by stretch (with one stretch,
  numpy's own mean, to the last digit; with several, equal to it within the rounding of a sum of n terms, about
  n·ε relative: 1e-12 over 200 000 steps).
- `decimation_rows`: the rows that keep a curve's look at a plot's resolution: in each of `bins` runs of rows,
  those of each column's least and greatest value, and the first and last rows (min/max per pixel column).
"""
from __future__ import annotations

import numpy as np

WINDOW_SLACK = 1e-9   # [s]: a sample stamped on a window's edge is in it, whatever the rounding of its time


class WindowExtremes:
    """Max |e| per column over the samples in a window, and its signed value (module docstring)."""

    def __init__(self, window: tuple[float, float]):
        self.window = (float(window[0]), float(window[1]))
        self.signed = None   # the value at the largest |e| so far, per column (an array)
        self.samples = 0

    def add(self, t: np.ndarray, e: np.ndarray) -> None:
        """One stretch: times (n,) [s] and values (n, columns), in time order after the stretches before."""
        t0, t1 = self.window
        inside = (t >= t0 - WINDOW_SLACK) & (t <= t1 + WINDOW_SLACK)
        if not inside.any():
            return
        ew = e[inside]
        signed = ew[np.argmax(np.abs(ew), axis=0), np.arange(ew.shape[1])]
        self.samples += int(inside.sum())
        if self.signed is None:
            self.signed = signed
        else:   # strictly larger: on a tie the earlier sample stays, as argmax over the whole run keeps it
            self.signed = np.where(np.abs(signed) > np.abs(self.signed), signed, self.signed)


class PeakRms:
    """max |e| and RMS per column, stretch by stretch (module docstring)."""

    def __init__(self):
        self.peak = None      # max |e| per column (an array, once a row is seen)
        self.squares = None   # Σ e² per column
        self.count = 0
        self.last = None      # the last row seen

    def add(self, e: np.ndarray) -> None:
        if not len(e):
            return
        peak, squares = np.max(np.abs(e), axis=0), np.sum(e ** 2, axis=0)
        self.peak = peak if self.peak is None else np.maximum(self.peak, peak)
        self.squares = squares if self.squares is None else self.squares + squares
        self.count += len(e)
        self.last = e[-1]

    def rms(self) -> np.ndarray:
        """√(Σ e² / n) per column (n = 0: NaN)."""
        if self.squares is None:
            return np.array([np.nan])
        return np.sqrt(self.squares / self.count)


def decimation_rows(values: np.ndarray, bins: int) -> np.ndarray:
    """The rows of `values` (n, columns) to draw it at `bins` columns of pixels: in each of `bins` equal runs of
    rows, each column's argmin and argmax, with the first and last rows; sorted, each once."""
    n = len(values)
    if n <= 2 * bins:
        return np.arange(n)
    keep = [np.array([0, n - 1])]
    for rows in np.array_split(np.arange(n), bins):
        part = values[rows]
        # NaN (a joint a message lacked) is never an extreme
        keep += [rows[np.argmin(np.where(np.isnan(part), np.inf, part), axis=0)],
                 rows[np.argmax(np.where(np.isnan(part), -np.inf, part), axis=0)]]
    return np.unique(np.concatenate(keep))
