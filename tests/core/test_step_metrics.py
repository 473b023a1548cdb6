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
