"""arm_rpp.pid_forms: the PID forms of the paper against their transfer functions, the series ↔ parallel
conversions (eqs 11-16), and the discrete PID law (filter, limit, anti-windup) against continuous time.

The closed-loop runs and scipy.signal are imported where used, and the slow tests come last: a mutant that a fast
test kills does not wait for them."""
import dataclasses
import math

import numpy as np
import pytest

from arm_rpp.controller import PID_FORM_OF
from arm_rpp.model import JOINT_NAMES, TRANSFER_FUNCTIONS
from arm_rpp.pid_forms import (
    ANTI_WINDUP, FORMS, TABLE2_GAINS, DiscretePid, PidGains, default_tracking_time, derivative_filter_time,
    parallel_to_series, pid_tf, printed_parallel_gains,
    printed_parallel_tf, printed_parallel_to_series, printed_series_gains, printed_series_tf,
    series_to_parallel, textbook_parallel_gains, textbook_parallel_tf, textbook_series_gains,
    textbook_series_tf)


def closed_loop_step(controller_tf, plant_tf, t):
    """Unit-reference step of C G/(1 + C G), continuous time."""
    import scipy.signal as sig
    (cn, cd), (gn, gd) = controller_tf, plant_tf
    ln, ld = np.polymul(cn, gn), np.polymul(cd, gd)
    return sig.step((ln, np.polyadd(ld, ln)), T=t)[1]


def same_ratio(tf_a, tf_b):
    """num_a/den_a == num_b/den_b as polynomials (cross-multiplied)."""
    (na, da), (nb, db) = tf_a, tf_b
    left, right = np.polymul(na, db), np.polymul(nb, da)
    return np.allclose(np.trim_zeros(left, "f"), np.trim_zeros(right, "f"), rtol=1e-12, atol=1e-12)


# --- the forms' gains and transfer functions, worked out by hand --------------------------------------------------

def test_table_2_is_the_sources_gains():
    assert TABLE2_GAINS == {"joint1": (10.0, 4.0, 0.45), "joint2": (30.0, 6.0, 0.35), "joint3": (20.0, 6.0, 0.90)}
    assert FORMS == {"printed_parallel": printed_parallel_gains, "textbook_parallel": textbook_parallel_gains,
                     "printed_series": printed_series_gains, "textbook_series": textbook_series_gains}


def test_each_forms_gains_for_joint_1_by_hand():
    """K = 10, Ti = 4, Td = 0.45: eq 9 and eq 10 integrate with 1/Ti = 0.25, the textbook forms with K/Ti = 2.5;
    the series forms add Td/Ti = 0.1125 (times K for the textbook one) to the proportional gain."""
    assert printed_parallel_gains(10.0, 4.0, 0.45) == PidGains(10.0, 0.25, 4.5)
    assert textbook_parallel_gains(10.0, 4.0, 0.45) == PidGains(10.0, 2.5, 4.5)
    assert printed_series_gains(10.0, 4.0, 0.45) == PidGains(10.1125, 0.25, 4.5)
    assert textbook_series_gains(10.0, 4.0, 0.45) == pytest.approx(PidGains(11.125, 2.5, 4.5))


def test_each_forms_transfer_function_for_joint_1_by_hand():
    def same(tf, num, den):
        np.testing.assert_allclose(tf[0], num, rtol=1e-14)
        np.testing.assert_allclose(tf[1], den, rtol=1e-14)
    same(printed_parallel_tf(10.0, 4.0, 0.45), [18.0, 40.0, 1.0], [4.0, 0.0])        # (K Ti Td s² + K Ti s + 1)/(Ti s)
    same(textbook_parallel_tf(10.0, 4.0, 0.45), [18.0, 40.0, 10.0], [4.0, 0.0])      # K (Ti Td s² + Ti s + 1)/(Ti s)
    same(printed_series_tf(10.0, 4.0, 0.45), [18.0, 40.45, 1.0], [4.0, 0.0])         # (1 + Td s)(1 + K Ti s)/(Ti s)
    same(textbook_series_tf(10.0, 4.0, 0.45), [18.0, 44.5, 10.0], [4.0, 0.0])        # K (1 + Ti s)(1 + Td s)/(Ti s)


def test_the_pid_laws_transfer_function_with_and_without_its_filter():
    gains = PidGains(kp=2.0, ki=3.0, kd=0.5)
    num, den = pid_tf(gains)
    assert num.tolist() == [0.5, 2.0, 3.0] and den.tolist() == [1.0, 0.0]            # (kd s² + kp s + ki)/s
    num, den = pid_tf(gains, 10.0)          # Tf = (kd/kp)/N = 0.025: ((kp s + ki)(1 + Tf s) + kd s²)/(s (1 + Tf s))
    np.testing.assert_allclose(num, [0.55, 2.075, 3.0], rtol=1e-14)
    np.testing.assert_allclose(den, [0.025, 1.0, 0.0], rtol=1e-14)


def test_the_derivative_filter_time():
    assert derivative_filter_time(PidGains(2.0, 3.0, 0.5), 10.0) == pytest.approx(0.025)
    assert derivative_filter_time(PidGains(2.0, 3.0, -0.5), 10.0) == pytest.approx(0.025)     # |Td| / N
    assert derivative_filter_time(PidGains(2.0, 3.0, 0.5), math.inf) == 0.0
    assert derivative_filter_time(PidGains(2.0, 3.0, 0.0), 10.0) == 0.0
    with pytest.raises(ValueError, match=r"^derivative filter N must be > 0, got 0\.0$"):
        derivative_filter_time(PidGains(2.0, 3.0, 0.5), 0.0)
    with pytest.raises(ValueError, match=r"^a derivative filter Td/N needs kp != 0 \(Td = kd/kp\)$"):
        derivative_filter_time(PidGains(0.0, 3.0, 0.5), 10.0)


def test_series_and_parallel_by_hand():
    """Series (3, 2, 0.5) is parallel (3·2.5/2, 2.5, 1/2.5) and back: 1 − 4·0.4/2.5 = 0.36, its root 0.6."""
    assert series_to_parallel(3.0, 2.0, 0.5) == pytest.approx((3.75, 2.5, 0.4))
    assert parallel_to_series(3.75, 2.5, 0.4) == pytest.approx((3.0, 2.0, 0.5))
    assert parallel_to_series(2.0, 4.0, 1.0) == (1.0, 2.0, 2.0)       # Ti = 4 Td: a double zero, still real
    with pytest.raises(ValueError, match=r"^no series form: Ti = 1\.0 < 4 Td = 1\.2 \(complex PID zeros\)$"):
        parallel_to_series(1.0, 1.0, 0.3)


def test_printed_eqs_14_to_16_by_hand():
    root = math.sqrt(0.06)                  # (1 − 4·0.1)/10
    assert printed_parallel_to_series(2.0, 10.0, 0.1) == pytest.approx((1 + root, 5 * (1 - root), 0.05 * (1 - root)))
    assert printed_parallel_to_series(2.0, 10.0, 0.25) == (1.0, 5.0, 0.125)          # the root of 0
    with pytest.raises(ValueError, match=r"^eqs 14-16 take sqrt\(\(1 - 4Td\)/Ti\) = sqrt\(-0\.2\) for Ti=4\.0, "
                                         r"Td=0\.45$"):
        printed_parallel_to_series(10.0, 4.0, 0.45)


# --- the discrete law, sample by sample ---------------------------------------------------------------------------

def test_the_discrete_pid_by_hand_with_its_filter():
    """kp = 2, ki = 3, kd = 0.5, N = 10 (Tf = 0.025), dt = 0.01, errors 1, 1, 0.5 from rest:
    D_k = (Tf D_{k−1} + kd (e_k − e_{k−1}))/(Tf + dt), u_k = kp e_k + I_k + D_k, I_{k+1} = I_k + dt ki e_k."""
    pid = DiscretePid(PidGains(2.0, 3.0, 0.5), n=10.0)
    assert (pid.n, pid.filter_time, pid.u_min, pid.u_max, pid.anti_windup) == (10.0, 0.025, -math.inf, math.inf,
                                                                              "conditional")
    d0 = 0.5 / 0.035
    d1 = 0.025 * d0 / 0.035
    d2 = (0.025 * d1 + 0.5 * (0.5 - 1.0)) / 0.035
    assert pid.update(1.0, 0.01) == pytest.approx(2.0 + d0, rel=1e-14)
    assert pid.update(1.0, 0.01) == pytest.approx(2.0 + 0.03 + d1, rel=1e-14)
    assert pid.update(0.5, 0.01) == pytest.approx(1.0 + 0.06 + d2, rel=1e-12)
    assert (pid.integral, pid.previous_error) == (pytest.approx(0.075), 0.5)
    pid.reset()
    assert (pid.integral, pid.derivative, pid.previous_error) == (0.0, 0.0, 0.0)


def test_the_gains_are_immutable_and_the_default_filter_is_n_1000():
    gains = PidGains(1.0, 2.0, 3.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        gains.kp = 5.0
    assert DiscretePid(gains).n == 1000.0


def test_a_filter_below_n_1_and_a_unit_derivative_gain():
    assert derivative_filter_time(PidGains(2.0, 3.0, 0.5), 0.5) == pytest.approx(0.5)
    assert derivative_filter_time(PidGains(2.0, 3.0, 1.0), 10.0) == pytest.approx(0.05)


def test_no_derivative_needs_no_filter_whatever_kp():
    assert derivative_filter_time(PidGains(0.0, 3.0, 0.0), 10.0) == 0.0
    assert derivative_filter_time(PidGains(0.0, 3.0, 0.5), math.inf) == 0.0


def test_a_saturated_pd_has_no_integral_to_hold():
    pid = DiscretePid(PidGains(10.0, 0.0, 0.0), u_min=-1.0, u_max=1.0)
    assert pid.update(1.0, 0.01) == 1.0 and pid.integral == 0.0


def test_conditional_integration_lets_a_weak_integral_pull_out_of_the_limit():
    """ki = 0.1: the saturation (u − v = −2) times the increment (−0.1) is 0.2, small but positive: integrate."""
    pid = DiscretePid(PidGains(1.0, 0.1, 0.0), u_min=-2.0, u_max=2.0)
    pid.integral = 5.0
    assert pid.update(-1.0, 0.01) == 2.0
    assert pid.integral == pytest.approx(5.0 - 0.001)


def test_a_sample_needs_a_positive_period():
    with pytest.raises(ValueError, match=r"^dt must be > 0, got 0\.0$"):
        DiscretePid(PidGains(1.0, 1.0, 0.0)).update(1.0, 0.0)


@pytest.mark.parametrize("error", [5.0, -5.0])
def test_conditional_integration_stops_while_saturated_and_pushing_further(error):
    """PI kp = 1, ki = 10, |u| ≤ 2, dt = 0.01: an error of ±5 saturates (v = ±5); the integral holds."""
    pid = DiscretePid(PidGains(1.0, 10.0, 0.0), u_min=-2.0, u_max=2.0)
    assert pid.update(error, 0.01) == math.copysign(2.0, error) and pid.integral == 0.0
    assert pid.update(-0.5 * math.copysign(1.0, error), 0.01) == -0.5 * math.copysign(1.0, error)
    assert pid.integral == pytest.approx(-0.05 * math.copysign(1.0, error))     # unsaturated: it integrates


def test_conditional_integration_goes_on_when_the_integral_pulls_out_of_the_limit():
    pid = DiscretePid(PidGains(1.0, 10.0, 0.0), u_min=-2.0, u_max=2.0)
    pid.integral = 5.0                      # wound up: v = 5 − 1 = 4 saturates high while the error is negative
    assert pid.update(-1.0, 0.01) == 2.0
    assert pid.integral == pytest.approx(4.9)


def test_without_anti_windup_the_integral_winds_up():
    pid = DiscretePid(PidGains(1.0, 10.0, 0.0), u_min=-2.0, u_max=2.0, anti_windup="none")
    assert pid.update(5.0, 0.01) == 2.0 and pid.integral == pytest.approx(0.5)


def test_back_calculation_feeds_the_saturation_back_over_the_tracking_time():
    """PI: Tt = Ti = kp/ki = 0.1 s; I += dt (ki e + (u − v)/Tt) = 0.01 (50 − 3/0.1) = 0.2."""
    pid = DiscretePid(PidGains(1.0, 10.0, 0.0), u_min=-2.0, u_max=2.0, anti_windup="back_calculation")
    assert pid.tracking_time == pytest.approx(0.1)
    assert pid.update(5.0, 0.01) == 2.0 and pid.integral == pytest.approx(0.2)
    slow = DiscretePid(PidGains(1.0, 10.0, 0.0), u_min=-2.0, u_max=2.0, anti_windup="back_calculation",
                       tracking_time=1.0)
    slow.update(5.0, 0.01)
    assert slow.integral == pytest.approx(0.47)
    unsaturated = DiscretePid(PidGains(1.0, 10.0, 0.0), u_max=10.0, anti_windup="back_calculation")
    unsaturated.update(5.0, 0.01)
    assert unsaturated.integral == pytest.approx(0.5)


def test_the_default_tracking_time():
    """Åström & Hägglund's √(Ti Td) for a PID, Ti for a PI, 1/|ki| for a pure I, no tracking without an I."""
    assert default_tracking_time(PidGains(2.0, 0.5, 1.0)) == pytest.approx(math.sqrt(4.0 * 0.5))
    assert default_tracking_time(PidGains(-2.0, 0.5, 1.0)) == pytest.approx(math.sqrt(4.0 * 0.5))
    assert default_tracking_time(PidGains(2.0, 0.5, 0.0)) == pytest.approx(4.0)
    assert default_tracking_time(PidGains(0.0, -0.5, 0.0)) == pytest.approx(2.0)
    assert default_tracking_time(PidGains(2.0, 0.0, 1.0)) == math.inf


def test_the_laws_settings_are_checked():
    gains = PidGains(1.0, 1.0, 0.1)
    with pytest.raises(ValueError, match=r"^need u_min < u_max, got 1\.0, 1\.0$"):
        DiscretePid(gains, u_min=1.0, u_max=1.0)
    with pytest.raises(ValueError, match=r"^anti_windup must be one of \('conditional', 'back_calculation', 'none'\), "
                                         r"got 'magic'$"):
        DiscretePid(gains, anti_windup="magic")
    with pytest.raises(ValueError, match=r"^tracking_time must be > 0, got 0\.0$"):
        DiscretePid(gains, tracking_time=0.0)
    assert ANTI_WINDUP == ("conditional", "back_calculation", "none")


# --- PID forms and conversions -----------------------------------------------------------------------------------

@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_each_form_transfer_function_matches_its_parallel_gains(joint):
    gains = TABLE2_GAINS[joint]
    assert same_ratio(printed_parallel_tf(*gains), pid_tf(printed_parallel_gains(*gains)))
    assert same_ratio(textbook_parallel_tf(*gains), pid_tf(textbook_parallel_gains(*gains)))
    assert same_ratio(printed_series_tf(*gains), pid_tf(printed_series_gains(*gains)))
    assert same_ratio(textbook_series_tf(*gains), pid_tf(textbook_series_gains(*gains)))
    # The two printed forms share the integral gain 1/Ti; the textbook ones use K/Ti.
    assert printed_parallel_gains(*gains).ki == pytest.approx(1 / gains[1])
    assert textbook_parallel_gains(*gains).ki == pytest.approx(gains[0] / gains[1])


@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_parallel_series_conversion_round_trips_and_keeps_the_controller(joint):
    K, Ti, Td = TABLE2_GAINS[joint]
    series = parallel_to_series(K, Ti, Td)
    assert series_to_parallel(*series) == pytest.approx((K, Ti, Td), rel=1e-12)
    assert same_ratio(textbook_series_tf(*series), textbook_parallel_tf(K, Ti, Td))
    assert series[1] >= series[2] > 0  # Ti' ≥ Td'
    assert parallel_to_series(*series_to_parallel(3.0, 2.0, 0.5)) == pytest.approx((3.0, 2.0, 0.5), rel=1e-12)


def test_parallel_to_series_needs_ti_at_least_4_td():
    with pytest.raises(ValueError):
        parallel_to_series(1.0, 1.0, 0.3)


@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_printed_eqs_14_to_16_take_the_root_of_a_negative_number(joint):
    K, Ti, Td = TABLE2_GAINS[joint]
    assert (1 - 4 * Td) / Ti < 0  # Td > 0.25 in every row of Table 2
    with pytest.raises(ValueError, match="sqrt"):
        printed_parallel_to_series(K, Ti, Td)


def test_printed_eqs_14_to_16_do_not_invert_eqs_11_to_13_where_they_are_real():
    parallel = (2.0, 10.0, 0.1)  # (1 − 4 Td)/Ti = 0.06 ≥ 0
    series = printed_parallel_to_series(*parallel)
    assert not np.allclose(series_to_parallel(*series), parallel, rtol=1e-2)


# --- discrete PID ------------------------------------------------------------------------------------------------

def test_discrete_pid_terms():
    dt = 0.01
    pid = DiscretePid(PidGains(kp=2.0, ki=3.0, kd=0.5), n=math.inf)
    assert pid.update(1.0, dt) == pytest.approx(2.0 + 0.5 / dt)  # P + derivative kick, integral still 0
    assert pid.update(1.0, dt) == pytest.approx(2.0 + 3.0 * dt)  # integral of the first sample
    pid.reset()
    assert pid.update(0.0, dt) == 0.0


def test_no_limit_means_anti_windup_is_irrelevant():
    gains = printed_series_gains(*TABLE2_GAINS["joint1"])
    a = DiscretePid(gains, anti_windup="back_calculation", tracking_time=0.01)
    b = DiscretePid(gains, anti_windup="none")
    errors = np.sin(np.linspace(0, 5, 200))
    assert [a.update(e, 0.01) for e in errors] == [b.update(e, 0.01) for e in errors]


@pytest.mark.parametrize("joint", JOINT_NAMES)
@pytest.mark.parametrize("controller", ["pid_parallel", "pid_interactive"])
def test_discrete_pid_loop_matches_the_continuous_closed_loop(joint, controller):
    """Sampled loop (dt = 1 ms, ZOH) vs C G/(1 + C G): the ZOH's half-sample delay makes the gap O(dt).

    Tolerances, in % of the step of 10: 0.75 % against the same law in continuous time (derivative filter
    included), 1.5 % against the ideal PID of the source; halving dt about halves the first gap.
    """
    from arm_rpp.experiment import simulate_step
    gains = FORMS[PID_FORM_OF[controller]](*TABLE2_GAINS[joint])
    plant_tf = TRANSFER_FUNCTIONS[joint]
    n = DiscretePid(gains).n
    gaps = []
    for dt in (1e-3, 5e-4):
        t, y, _ = simulate_step(joint, controller, 8.0, dt)
        gaps.append(np.max(np.abs(y - 10 * closed_loop_step(pid_tf(gains, n), plant_tf, t))))
        if dt == 1e-3:
            assert np.max(np.abs(y - 10 * closed_loop_step(pid_tf(gains), plant_tf, t))) < 0.15
    assert gaps[0] < 0.075
    assert 1.6 < gaps[0] / gaps[1] < 2.4


def test_output_limit_and_anti_windup():
    """Joint 2, textbook parallel PID (integral gain K/Ti = 5), |u| ≤ 20.

    The output is clamped in every mode; conditional integration cuts the windup overshoot; back-calculation
    also removes it, but it unloads the derivative kick's saturation into the integral and rises far slower —
    the reason conditional integration is the default.
    """
    from arm_analysis.step_metrics import step_metrics
    from arm_rpp.experiment import simulate_step
    gains = textbook_parallel_gains(*TABLE2_GAINS["joint2"])
    runs = {}
    for mode in ("conditional", "back_calculation", "none"):
        pid = DiscretePid(gains, u_min=-20.0, u_max=20.0, anti_windup=mode)
        t, y, u = simulate_step("joint2", lambda r, x, yk, dt: pid.update(r - yk, dt), 40.0, 1e-3)
        assert np.max(np.abs(u)) == pytest.approx(20.0)
        runs[mode] = step_metrics(t, y, u, target=10.0)
    assert runs["conditional"].overshoot_pct < 0.25 * runs["none"].overshoot_pct
    assert runs["conditional"].settling_time < runs["none"].settling_time
    assert runs["back_calculation"].overshoot_pct < runs["none"].overshoot_pct
    assert runs["back_calculation"].rise_time > 3 * runs["conditional"].rise_time
    with pytest.raises(ValueError):
        DiscretePid(gains, anti_windup="magic")


def test_default_derivative_filter_leaves_the_ideal_responses_within_1_percent():
    t = np.linspace(0.0, 20.0, 20001)
    for joint in JOINT_NAMES:
        for form in FORMS.values():
            gains = form(*TABLE2_GAINS[joint])
            filtered = closed_loop_step(pid_tf(gains, DiscretePid(gains).n), TRANSFER_FUNCTIONS[joint], t)
            ideal = closed_loop_step(pid_tf(gains), TRANSFER_FUNCTIONS[joint], t)
            assert np.max(np.abs(filtered - ideal)) < 0.01
