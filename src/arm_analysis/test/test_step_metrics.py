"""Step metrics against responses whose metrics are known analytically."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from arm_analysis.step_metrics import held_rms, step_metrics

DT = 1e-3


def second_order_step(t, zeta, wn):
    """Unit step response of wn²/(s² + 2ζ wn s + wn²), 0 < ζ < 1."""
    wd = wn * math.sqrt(1 - zeta ** 2)
    phi = math.acos(zeta)
    return 1 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / math.sqrt(1 - zeta ** 2)


@pytest.mark.parametrize("zeta, wn", [(0.2, 1.0), (0.5, 3.0), (0.7, 0.5)])
def test_second_order_against_analytic(zeta, wn):
    t = np.arange(0.0, 40.0 / (zeta * wn), DT)
    m = step_metrics(t, 2.5 * second_order_step(t, zeta, wn), target=2.5)

    assert m.overshoot_pct == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)), abs=1e-3)
    # Crossing times of the analytic response, found by root finding on the exact formula.
    y = lambda s, level: second_order_step(np.array(s), zeta, wn) - level  # noqa: E731
    t_peak = math.pi / (wn * math.sqrt(1 - zeta ** 2))
    rise = brentq(y, 0, t_peak, args=(0.9,)) - brentq(y, 0, t_peak, args=(0.1,))
    assert m.rise_time == pytest.approx(rise, abs=1e-5)
    # Last time |y − 1| = 2 %: scan the analytic response finely, then refine the last crossing.
    tf = np.arange(0.0, t[-1], DT / 10)
    outside = np.nonzero(np.abs(second_order_step(tf, zeta, wn) - 1) > 0.02)[0][-1]
    e = lambda s: abs(second_order_step(np.array(s), zeta, wn) - 1) - 0.02  # noqa: E731
    assert m.settling_time == pytest.approx(brentq(e, tf[outside], tf[outside + 1]), abs=1e-3)


def test_first_order_has_closed_form_times():
    tau = 0.8
    t = np.arange(0.0, 20.0, DT)
    m = step_metrics(t, 1 - np.exp(-t / tau), target=1.0)
    assert m.overshoot_pct == 0.0
    assert m.rise_time == pytest.approx(tau * math.log(9), abs=1e-6)
    assert m.settling_time == pytest.approx(tau * math.log(50), abs=1e-6)


def test_negative_step_and_offset_start_give_the_same_metrics():
    t = np.arange(0.0, 30.0, DT)
    y = second_order_step(t, 0.4, 1.5)
    up = step_metrics(t, y, target=1.0)
    down = step_metrics(t, 3.0 - 2.0 * y, target=1.0)  # from 3 down to 1
    assert down.overshoot_pct == pytest.approx(up.overshoot_pct, abs=1e-9)
    assert down.rise_time == pytest.approx(up.rise_time, abs=1e-9)
    assert down.settling_time == pytest.approx(up.settling_time, abs=1e-9)


def test_target_defaults_to_the_last_sample():
    t = np.arange(0.0, 10.0, DT)
    y = 4.0 * (1 - np.exp(-t))
    assert step_metrics(t, y).settling_time == pytest.approx(step_metrics(t, y, target=y[-1]).settling_time)


def test_unreached_target_gives_nan_times():
    t = np.arange(0.0, 5.0, DT)
    m = step_metrics(t, 0.5 * (1 - np.exp(-t)), target=1.0)  # stalls at 50 %
    assert math.isnan(m.rise_time)
    assert math.isnan(m.settling_time)
    assert m.overshoot_pct == 0.0


def test_effort_metrics():
    t = np.arange(0.0, 2.0 + DT / 2, DT)  # two full periods of 1 s
    u = np.where((t % 1.0) < 0.5, 3.0, -1.0)  # held square wave: RMS = √((9 + 1)/2)
    m = step_metrics(t, 1 - np.exp(-5 * t), u, target=1.0)
    assert m.peak_abs_u == 3.0
    assert m.rms_u == pytest.approx(math.sqrt(5.0), rel=1e-3)
    assert held_rms(np.array([0.0, 1.0, 3.0]), np.array([2.0, 1.0, 99.0])) == pytest.approx(math.sqrt(2.0))
    assert math.isnan(step_metrics(t, 1 - np.exp(-5 * t)).peak_abs_u)


def test_rejects_bad_input():
    t = np.arange(0.0, 1.0, DT)
    with pytest.raises(ValueError):
        step_metrics(t, np.zeros_like(t), target=0.0)
    with pytest.raises(ValueError):
        step_metrics(t[::-1], t)
    with pytest.raises(ValueError):
        step_metrics(t, t[:-1])


def test_linear_interpolation_is_exact_on_a_piecewise_linear_response():
    # Straight between samples, kinked at each: the crossings worked out by hand.
    t = np.arange(6.0)
    m = step_metrics(t, [0.0, 0.05, 0.3, 0.95, 1.1, 1.0], target=1.0)
    assert m.overshoot_pct == pytest.approx(10.0, rel=1e-12)
    t10 = 1 + 0.05 / 0.25      # between 0.05 and 0.3
    t90 = 2 + 0.6 / 0.65       # between 0.3 and 0.95
    assert m.rise_time == pytest.approx(t90 - t10, rel=1e-12)
    # |y − 1| − 2 %: 0.08 at t = 4 (the last sample outside), −0.02 at t = 5.
    assert m.settling_time == pytest.approx(4 + 0.08 / 0.10, rel=1e-12)


def test_a_level_touched_exactly_is_reached_there():
    # y touches 10 % at t = 1, falls back, and crosses again later: the first reaching counts.
    m = step_metrics(np.arange(5.0), [0.0, 0.1, 0.05, 0.5, 1.0], target=1.0)
    assert m.rise_time == pytest.approx((3 + 0.4 / 0.5) - 1.0, rel=1e-12)


def test_zero_to_hundred_percent_rise_time_of_an_underdamped_response():
    # The 0-100 % rise time: the first time the response reaches its target, t_r = (π − acos ζ) / ω_d.
    zeta, wn = 0.5, 3.0
    t = np.arange(0.0, 10.0, DT)
    m = step_metrics(t, second_order_step(t, zeta, wn), target=1.0, rise_levels=(0.0, 1.0))
    assert m.rise_time == pytest.approx((math.pi - math.acos(zeta)) / (wn * math.sqrt(1 - zeta ** 2)), abs=1e-5)


def test_metrics_do_not_depend_on_where_the_time_axis_starts():
    # A window cut out of a longer recording starts at its own t[0]; settling is measured from there.
    t = np.arange(0.0, 20.0, DT)
    y, u = second_order_step(t, 0.3, 2.0), np.cos(3 * t) + 0.2
    at_zero, later = step_metrics(t, y, u, target=1.0), step_metrics(t + 5.0, y, u, target=1.0)
    for field, value in at_zero.as_dict().items():
        assert getattr(later, field) == pytest.approx(value, abs=1e-9), field


def test_the_settling_band_is_closed():
    # On the band's edge (|y − y∞| = band, exact in binary) counts as settled, at the last sample too.
    m = step_metrics(np.arange(3.0), [0.0, 1.25, 1.25], target=1.0, settling_band=0.25)
    assert m.settling_time == pytest.approx(1.0, rel=1e-12)
    # A band as wide as the step holds the response from its first sample: settled at once.
    assert step_metrics(np.arange(3.0), [0.0, 0.5, 1.0], target=1.0, settling_band=1.0).settling_time == 0.0


def test_leaving_the_band_at_the_last_sample_is_not_settled():
    m = step_metrics(np.arange(4.0), [0.0, 1.0, 1.0, 1.5], target=1.0)
    assert math.isnan(m.settling_time)


def test_two_samples_are_enough():
    m = step_metrics([0.0, 1.0], [0.0, 1.0])
    assert m.overshoot_pct == 0.0
    assert m.rise_time == pytest.approx(0.8, rel=1e-12)          # 0.1 to 0.9 on the line
    assert m.settling_time == pytest.approx(0.98, rel=1e-12)     # the line enters the 2 % band at 0.98


def test_without_a_target_the_last_sample_is_the_target():
    # As MATLAB's stepinfo: y∞ = y[-1] = 1, so the peak of 2 is a 100 % overshoot.
    assert step_metrics(np.arange(4.0), [0.0, 2.0, 1.5, 1.0]).overshoot_pct == pytest.approx(100.0, rel=1e-12)


def test_a_result_is_a_value():
    m = step_metrics([0.0, 1.0], [0.0, 1.0])
    with pytest.raises(AttributeError):
        m.rise_time = 0.0


def test_rejections_say_what_is_wrong():
    def message(*args, **kwargs):
        with pytest.raises(ValueError) as err:
            step_metrics(*args, **kwargs)
        return str(err.value)

    assert message([0.0], [1.0]) == "t and y must be 1-D of the same length >= 2, got (1,), (1,)"
    assert message([0.0, 1.0, 1.0, 2.0], [0.0, 0.5, 0.7, 1.0]) == "t must be strictly increasing"
    assert message([0.0, 1.0], [0.5, 0.7], target=0.5) == "zero step: the target equals the initial value"
    with pytest.raises(ValueError) as err:
        held_rms(np.arange(3.0), [1.0, 2.0])
    assert str(err.value) == "u must have the shape of t (3,), got (2,)"
