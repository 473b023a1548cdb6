"""A step response's metrics (arm_analysis.step_metrics) gathered stretch by stretch, in memory of a few numbers.

    step = StepStream(target=0.8)
    for t, y, u in stretches:          # consecutive samples, in time order
        step.add(t, y, u)
    step.metrics()                     # == step_metrics(t_all, y_all, u_all, target=0.8)

Each stretch is read with the previous stretch's last sample before it, so a crossing or the settling band's
entry between two stretches is interpolated between the same two samples as over the whole response: the
overshoot, rise and settling times and the peak effort are step_metrics' to the last digit; the RMS effort sums
its stretches' partial sums (equal within the rounding of a sum). `u[k]` is held over [t_k, t_k+1), so the last
sample's effort is not in the RMS. Without `u` the effort's metrics are NaN, as step_metrics gives them.
"""
from __future__ import annotations

import math

import numpy as np

from arm_analysis.step_metrics import StepMetrics, first_crossing


class StepStream:
    """The metrics of one step response towards `target` (module docstring)."""

    def __init__(self, target: float, settling_band: float = 0.02, rise_levels: tuple[float, float] = (0.1, 0.9)):
        self.target, self.band, self.levels = float(target), settling_band, rise_levels
        self.y0 = None
        self.count = 0
        self.z_max = -math.inf
        self.crossings = [math.nan, math.nan]   # the first time each rise level is reached
        self.entered = 0.0                      # the band's last entry (0: never outside), from the first sample
        self.outside_at_end = False
        self.with_effort = None
        self.peak_u, self.u_squares = -math.inf, 0.0
        self.t0 = self.last = None              # the first sample's time, and the last (t, z, u)

    def add(self, t, y, u=None) -> None:
        """More samples: times [s] after the last one's, values and (optionally) the effort held from each."""
        t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
        if not len(t):
            return
        if self.y0 is None:
            self.y0, self.t0 = float(y[0]), float(t[0])
            if self.target == self.y0:
                raise ValueError("zero step: the target equals the initial value")
            self.with_effort = u is not None
        z = (y - self.y0) / (self.target - self.y0)
        u = np.full(len(t), math.nan) if u is None else np.asarray(u, dtype=float)
        if self.with_effort:
            self.peak_u = max(self.peak_u, float(np.max(np.abs(u))))
        if self.last is not None:          # the previous stretch's last sample, before this one
            t, z, u = (np.concatenate([[self.last[i]], a]) for i, a in enumerate((t, z, u)))
        self.count += len(t) - (self.last is not None)
        self.z_max = max(self.z_max, float(np.max(z)))
        for k, level in enumerate(self.levels):
            if math.isnan(self.crossings[k]):
                self.crossings[k] = first_crossing(t, z, level)
        self._settling(t, z)
        if self.with_effort:
            self.u_squares += float(np.sum(u[:-1] ** 2 * np.diff(t)))
        self.last = (float(t[-1]), float(z[-1]), float(u[-1]))

    def _settling(self, t: np.ndarray, z: np.ndarray) -> None:
        err = np.abs(z - 1.0) - self.band
        outside = np.nonzero(err > 0)[0]
        self.outside_at_end = bool(err[-1] > 0)
        if outside.size and not self.outside_at_end:   # entered the band for good (so far) in this stretch
            i = int(outside[-1])
            self.entered = float(t[i] + err[i] / (err[i] - err[i + 1]) * (t[i + 1] - t[i]) - self.t0)

    def metrics(self) -> StepMetrics:
        """step_metrics of every sample added (at least two)."""
        if self.count < 2:
            raise ValueError(f"t and y must hold at least 2 samples, got {self.count}")
        span = self.last[0] - self.t0
        return StepMetrics(
            overshoot_pct=100.0 * max(0.0, self.z_max - 1.0),
            rise_time=self.crossings[1] - self.crossings[0],
            settling_time=math.nan if self.outside_at_end else self.entered,
            peak_abs_u=self.peak_u if self.with_effort else math.nan,
            rms_u=math.sqrt(self.u_squares / span) if self.with_effort else math.nan,
        )
