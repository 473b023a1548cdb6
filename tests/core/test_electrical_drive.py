"""The electrical drive (armature + chopper + PI current loop) against independent integration and physics."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arm_motor_drive.electrical import ArmatureDrive, ElectricalDrive, segment

DRIVE = ArmatureDrive(R_a=1.0, L_a=0.002, k_b=0.8, V_s=400.0, pwm_hz=20_000.0, bandwidth_hz=1_000.0)


def test_a_segment_matches_numerical_integration():
    i0, v, emf, s = 3.0, 48.0, 10.0, 7e-4
    sol = solve_ivp(lambda t, y: [(v - DRIVE.R_a * y[0] - emf) / DRIVE.L_a, y[0], y[0] ** 2],
                    (0, s), [i0, 0.0, 0.0], rtol=1e-12, atol=1e-12)
    assert np.allclose(segment(i0, v, emf, s, DRIVE), sol.y[:, -1], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("switching", [False, True])
def test_energy_balances_over_a_period(switching):
    """Supply energy = copper loss + mechanical work k_b·ω·∫i + change of the magnetic energy."""
    drive = ArmatureDrive(**{**DRIVE.__dict__, "switching": switching})
    d = ElectricalDrive(drive, 2, 1e-3)
    omega = np.array([20.0, -35.0])
    for i_ref in ([10.0, -5.0], [30.0, 12.0], [-8.0, 0.0]):
        i0 = d.current.copy()
        r = d.run(i_ref, omega)
        mechanical = drive.k_b * omega * r.i_mean * 1e-3
        magnetic = drive.L_a / 2 * (r.i_end ** 2 - i0 ** 2)
        assert np.allclose(r.energy_j, r.copper_j + mechanical + magnetic, rtol=1e-9, atol=1e-12)


def test_unsaturated_loop_tracks_like_a_first_order_lag_of_its_bandwidth():
    d = ElectricalDrive(DRIVE, 1, 1 / DRIVE.pwm_hz)        # one PWM period per call: a fine trace
    w = 2 * math.pi * DRIVE.bandwidth_hz
    trace = [d.run([10.0], [0.0]).i_end[0] for _ in range(200)]
    t = np.arange(1, 201) / DRIVE.pwm_hz
    # The loop sampled at 20 kHz lags its continuous design i/i* = ω_c/(s + ω_c) by up to a sample.
    assert np.max(np.abs(np.array(trace) - 10 * (1 - np.exp(-w * t)))) < 10 * w / DRIVE.pwm_hz
    assert abs(trace[-1] - 10.0) < 1e-3


def test_back_emf_is_rejected_at_steady_state():
    d = ElectricalDrive(DRIVE, 2, 1e-3)
    for _ in range(20):
        r = d.run([5.0, -5.0], [100.0, -100.0])
    assert np.allclose(r.i_mean, [5.0, -5.0], atol=1e-6)
    assert np.allclose(r.v_mean, DRIVE.R_a * np.array([5.0, -5.0]) + DRIVE.k_b * np.array([100.0, -100.0]))


def test_low_supply_saturates_without_winding_up():
    low = ArmatureDrive(**{**DRIVE.__dict__, "V_s": 24.0})
    d = ElectricalDrive(low, 1, 1e-3)
    for _ in range(30):
        r = d.run([100.0], [0.0])                       # asks for 100 V
    assert r.v_saturated_s[0] == pytest.approx(1e-3)
    assert r.i_mean[0] == pytest.approx(low.V_s / low.R_a, rel=1e-6)   # the most the supply can push
    back = [d.run([5.0], [0.0]) for _ in range(10)]
    # Clamped integrator: the loop leaves saturation within the first period after the demand falls, and
    # what remains decays with the armature's τ = L_a/R_a (the mode the PI's zero cancels). A wound-up
    # integrator (30 ms at 76 A of error: some 14 kV) would hold the bridge at −V_s for many periods.
    assert back[0].v_saturated_s[0] < 1e-3 and back[1].v_saturated_s[0] == 0.0
    assert abs(back[1].i_mean[0] - 5.0) < 0.5 and abs(back[-1].i_mean[0] - 5.0) < 0.025
    assert max(r.i_end[0] for r in back) < low.V_s / low.R_a + 1e-9


def test_switching_mean_current_matches_the_averaged_bridge_within_its_ripple():
    averaged = ElectricalDrive(DRIVE, 1, 1e-3)
    switching = ElectricalDrive(ArmatureDrive(**{**DRIVE.__dict__, "switching": True}), 1, 1e-3)
    for k in range(20):
        i_ref, omega = [20.0 * math.sin(k / 3)], [50.0]
        a, s = averaged.run(i_ref, omega), switching.run(i_ref, omega)
    ripple = DRIVE.V_s / DRIVE.L_a / DRIVE.pwm_hz          # peak-to-peak bound of bipolar PWM
    assert abs(a.i_mean[0] - s.i_mean[0]) < ripple and a.v_mean[0] == pytest.approx(s.v_mean[0], rel=0.05)
    assert s.copper_j[0] > a.copper_j[0]                   # the ripple's own loss


def test_bad_combinations_name_the_parameter_and_the_allowed_range():
    with pytest.raises(ValueError, match=r"'bandwidth_hz' = 6000.0 .* at most pwm_hz/4 = 5000"):
        ArmatureDrive(**{**DRIVE.__dict__, "bandwidth_hz": 6000.0})
    with pytest.raises(ValueError, match=r"'pwm_hz' = 15500.0 .* multiple of 1/Ts = 1000"):
        ElectricalDrive(ArmatureDrive(**{**DRIVE.__dict__, "pwm_hz": 15500.0}), 2, 1e-3)
