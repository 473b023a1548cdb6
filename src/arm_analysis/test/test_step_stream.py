"""A step response's metrics gathered stretch by stretch (arm_analysis.step_stream) against step_metrics over the
whole response, the oracle: however the response is cut (single samples, a cut at a crossing), the same
overshoot, rise and settling times and peak effort to the last digit, the RMS effort within rounding."""
import math

import numpy as np
import pytest

from arm_analysis.step_metrics import step_metrics
from arm_analysis.step_stream import StepStream


def response(n=400, target=0.8, zeta=0.3, seed=0):
    """An underdamped step from 0.1 towards `target` with a little noise, and a held effort."""
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 10, n))
    wn = 2.0
    wd = wn * math.sqrt(1 - zeta ** 2)
    y = 0.1 + (target - 0.1) * (1 - np.exp(-zeta * wn * t) * np.cos(wd * t)) + rng.normal(0, 1e-4, n)
    return t, y, rng.normal(size=n)


def streamed(t, y, u, target, cuts):
    step = StepStream(target)
    for rows in np.split(np.arange(len(t)), cuts):
        step.add(t[rows], y[rows], None if u is None else u[rows])
    return step.metrics()


def same(parts, whole):
    assert parts.overshoot_pct == whole.overshoot_pct
    for name in ("rise_time", "settling_time", "peak_abs_u"):
        a, b = getattr(parts, name), getattr(whole, name)
        assert a == b or (math.isnan(a) and math.isnan(b)), name
    assert parts.rms_u == pytest.approx(whole.rms_u, rel=1e-12, nan_ok=True)


@pytest.mark.parametrize("seed", range(6))
def test_any_cut_gives_the_whole_responses_metrics(seed):
    t, y, u = response(seed=seed, zeta=0.1 + 0.15 * seed)
    whole = step_metrics(t, y, u, target=0.8)
    rng = np.random.default_rng(100 + seed)
    for cuts in ([], [1], [399], list(range(1, 400)), sorted(rng.choice(np.arange(1, 400), 12, replace=False))):
        same(streamed(t, y, u, 0.8, cuts), whole)
    assert not math.isnan(whole.rise_time) and whole.overshoot_pct > 0


def test_cuts_at_each_crossing_and_at_the_bands_entry_interpolate_between_the_same_samples():
    t, y, u = response(zeta=0.5)
    whole = step_metrics(t, y, u, target=0.8)
    z = (y - y[0]) / (0.8 - y[0])
    for level in (0.1, 0.9):
        i = int(np.nonzero(z >= level)[0][0])
        same(streamed(t, y, u, 0.8, [i]), whole)
        same(streamed(t, y, u, 0.8, [i - 1, i, i + 1]), whole)
    last_outside = int(np.nonzero(np.abs(z - 1) > 0.02)[0][-1])
    same(streamed(t, y, u, 0.8, [last_outside]), whole)
    same(streamed(t, y, u, 0.8, [last_outside + 1]), whole)


def test_a_falling_step_one_that_never_rises_one_that_never_settles_and_one_that_starts_settled():
    t = np.linspace(0, 1, 50)
    falling = 1.0 - 0.9 * (1 - np.exp(-8 * t))
    same(streamed(t, falling, None, 0.1, [10, 30]), step_metrics(t, falling, target=0.1))
    short = 0.5 * t                                   # reaches half the way: no rise time, never settles
    parts = streamed(t, short, None, 1.0, [25])
    same(parts, step_metrics(t, short, target=1.0))
    assert math.isnan(parts.rise_time) and math.isnan(parts.settling_time)
    leaves = np.where(t < 0.5, 1.0, 0.9) * (t > 0)     # in the band, then out of it at the end
    same(streamed(t, leaves, None, 1.0, [5, 40]), step_metrics(t, leaves, target=1.0))
    assert math.isnan(streamed(t, leaves, None, 1.0, [5, 40]).settling_time)
    at_once = np.concatenate([[0.0], np.ones(49)])     # in the band from the second sample
    same(streamed(t, at_once, None, 1.0, [1, 2]), step_metrics(t, at_once, target=1.0))
    assert streamed(t, at_once, None, 1.0, [1, 2]).settling_time == pytest.approx(t[1] * 0.98)


def test_without_effort_its_metrics_are_nan_and_too_few_samples_or_no_step_are_refused():
    t, y, _ = response()
    parts = streamed(t, y, None, 0.8, [100])
    assert math.isnan(parts.peak_abs_u) and math.isnan(parts.rms_u)
    step = StepStream(0.5)
    step.add([], [])
    step.add([0.0], [0.1])
    with pytest.raises(ValueError, match=r"^t and y must hold at least 2 samples, got 1$"):
        step.metrics()
    step.add([0.5], [0.5])                            # a straight line from 0.1 to the target over 0.5 s
    assert step.metrics().rise_time == pytest.approx(0.4, rel=1e-12)
    assert step.metrics().settling_time == pytest.approx(0.49, rel=1e-12)
    assert step.count == 2
    step.add([0.6], [0.5])
    assert step.count == 3
    with pytest.raises(ValueError, match=r"^zero step: the target equals the initial value$"):
        StepStream(0.3).add([0.0, 1.0], [0.3, 0.4])


def test_samples_exactly_on_a_level_or_on_the_bands_edge_count_as_step_metrics_counts_them():
    t = np.arange(6.0)
    on_levels = np.array([0.0, 0.1, 0.5, 0.9, 1.0, 1.0])     # the 10 % and 90 % levels met exactly
    for cuts in ([], [1], [2, 4]):
        same(streamed(t, on_levels, None, 1.0, cuts), step_metrics(t, on_levels, target=1.0))
    edge = np.array([0.0, 0.5, 0.5, 1.0, 1.0, 0.5])           # on a 0.5 band's edge, ending on it
    for cuts in ([], [2], [3, 5]):
        step = StepStream(1.0, settling_band=0.5)
        for rows in np.split(np.arange(6), cuts):
            step.add(t[rows], edge[rows])
        same(step.metrics(), step_metrics(t, edge, target=1.0, settling_band=0.5))
    assert step.metrics().settling_time == 1.0
    from_zero = StepStream(1.0, rise_levels=(0.0, 0.9))        # a level the first sample meets
    from_zero.add(t, on_levels)
    assert from_zero.metrics().rise_time == step_metrics(t, on_levels, target=1.0, rise_levels=(0.0, 0.9)).rise_time
    wide = StepStream(1.0, settling_band=1.0)                  # a band the response never leaves
    wide.add(t[:3], on_levels[:3])
    wide.add(t[3:], on_levels[3:])
    assert wide.metrics().settling_time == step_metrics(t, on_levels, target=1.0, settling_band=1.0).settling_time == 0
