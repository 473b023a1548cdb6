"""Step-response metrics from sampled (t, y, u); generic, no system-specific assumption.

With y0 = y[0], the target y∞ (the reference, or the last sample as MATLAB's ``stepinfo`` does) and the step
size Δ = y∞ − y0 (either sign):

    overshoot   = 100 · max(0, max_k s (y_k − y∞)) / |Δ|            s = sign(Δ)            [%]
    rise time   = t(y first reaches y0 + 0.9 Δ) − t(y first reaches y0 + 0.1 Δ)                  [s]
    settling    = t after which |y − y∞| ≤ 0.02 |Δ| for good, measured from t[0]                   [s]
    peak effort = max_k |u_k|
    RMS effort  = √(Σ u_k² (t_{k+1} − t_k) / (t_N − t_0))   u_k held from t_k to t_{k+1} (zero-order hold)

Crossing times are interpolated linearly between samples. A level never reached gives NaN (rise time); a
response still outside the band at the last sample gives NaN (settling time).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class StepMetrics:
    overshoot_pct: float
    rise_time: float
    settling_time: float
    peak_abs_u: float
    rms_u: float

    def as_dict(self) -> dict:
        return asdict(self)


def step_metrics(t, y, u=None, *, target: float | None = None, settling_band: float = 0.02,
                 rise_levels: tuple[float, float] = (0.1, 0.9)) -> StepMetrics:
    """Metrics of one sampled step response (module docstring); u optional (NaN effort metrics without it)."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 2:
        raise ValueError(f"t and y must be 1-D of the same length >= 2, got {t.shape}, {y.shape}")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    y_final = float(y[-1]) if target is None else float(target)
    step = y_final - y[0]
    if step == 0.0:
        raise ValueError("zero step: the target equals the initial value")
    # Normalised response: 0 at the start, 1 at the target, whatever the sign of the step.
    z = (y - y[0]) / step
    return StepMetrics(
        overshoot_pct=100.0 * max(0.0, float(np.max(z)) - 1.0),
        rise_time=first_crossing(t, z, rise_levels[1]) - first_crossing(t, z, rise_levels[0]),
        settling_time=settling_time(t, z, settling_band),
        peak_abs_u=math.nan if u is None else float(np.max(np.abs(u))),
        rms_u=math.nan if u is None else held_rms(t, u),
    )


def first_crossing(t: np.ndarray, z: np.ndarray, level: float) -> float:
    """First time z reaches `level` from below, interpolated; NaN if never."""
    above = np.nonzero(z >= level)[0]
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - z[i - 1]) / (z[i] - z[i - 1]) * (t[i] - t[i - 1]))


def settling_time(t: np.ndarray, z: np.ndarray, band: float) -> float:
    """Time (from t[0]) after which |z − 1| ≤ band for good; NaN if the last sample is outside the band."""
    err = np.abs(z - 1.0) - band
    if err[-1] > 0:
        return math.nan
    outside = np.nonzero(err > 0)[0]
    if outside.size == 0:
        return 0.0
    i = int(outside[-1])  # last sample outside; the band is entered between i and i+1
    crossing = t[i] + err[i] / (err[i] - err[i + 1]) * (t[i + 1] - t[i])
    return float(crossing - t[0])


def held_rms(t: np.ndarray, u) -> float:
    """RMS of u held from each sample to the next over [t[0], t[-1]]."""
    u = np.asarray(u, dtype=float)
    if u.shape != t.shape:
        raise ValueError(f"u must have the shape of t {t.shape}, got {u.shape}")
    return float(np.sqrt(np.sum(u[:-1] ** 2 * np.diff(t)) / (t[-1] - t[0])))
