"""The electrical drive (armature + chopper + PI current loop) against independent integration and physics."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arm_motor_drive.electrical import PERIOD_QUANTITIES, ArmatureDrive, ElectricalDrive, segment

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
    d = ElectricalDrive([drive] * 2, 1e-3)
    omega = np.array([20.0, -35.0])
    for i_ref in ([10.0, -5.0], [30.0, 12.0], [-8.0, 0.0]):
        i0 = d.current.copy()
        r = d.run(i_ref, omega)
        mechanical = drive.k_b * omega * r.i_mean * 1e-3
        magnetic = drive.L_a / 2 * (r.i_end ** 2 - i0 ** 2)
        assert np.allclose(r.energy_j, r.copper_j + mechanical + magnetic, rtol=1e-9, atol=1e-12)


def test_unsaturated_loop_tracks_like_a_first_order_lag_of_its_bandwidth():
    d = ElectricalDrive([DRIVE], 1 / DRIVE.pwm_hz)        # one PWM period per call: a fine trace
    w = 2 * math.pi * DRIVE.bandwidth_hz
    trace = [d.run([10.0], [0.0]).i_end[0] for _ in range(200)]
    t = np.arange(1, 201) / DRIVE.pwm_hz
    # The loop sampled at 20 kHz lags its continuous design i/i* = ω_c/(s + ω_c) by up to a sample.
    assert np.max(np.abs(np.array(trace) - 10 * (1 - np.exp(-w * t)))) < 10 * w / DRIVE.pwm_hz
    assert abs(trace[-1] - 10.0) < 1e-3


def test_back_emf_is_rejected_at_steady_state():
    d = ElectricalDrive([DRIVE] * 2, 1e-3)
    for _ in range(20):
        r = d.run([5.0, -5.0], [100.0, -100.0])
    assert np.allclose(r.i_mean, [5.0, -5.0], atol=1e-6)
    assert np.allclose(r.v_mean, DRIVE.R_a * np.array([5.0, -5.0]) + DRIVE.k_b * np.array([100.0, -100.0]))


def test_low_supply_saturates_without_winding_up():
    low = ArmatureDrive(**{**DRIVE.__dict__, "V_s": 24.0})
    d = ElectricalDrive([low], 1e-3)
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
    averaged = ElectricalDrive([DRIVE], 1e-3)
    switching = ElectricalDrive([ArmatureDrive(**{**DRIVE.__dict__, "switching": True})], 1e-3)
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
        ElectricalDrive([ArmatureDrive(**{**DRIVE.__dict__, "pwm_hz": 15500.0})] * 2, 1e-3)


def test_the_pi_is_designed_by_pole_zero_cancellation():
    w = 2 * math.pi * DRIVE.bandwidth_hz
    assert DRIVE.gains == (DRIVE.L_a * w, DRIVE.R_a * w)


def test_a_bandwidth_of_exactly_a_quarter_of_the_pwm_rate_is_allowed():
    assert ArmatureDrive(**{**DRIVE.__dict__, "bandwidth_hz": 5000.0}).bandwidth_hz == 5000.0


def test_the_control_period_holds_a_whole_number_of_pwm_periods():
    assert DRIVE.sub_periods(1e-3) == 20 and DRIVE.sub_periods(5e-5) == 1
    d = ElectricalDrive([DRIVE], 1e-3)
    assert (d.n, d.period) == ([20], 1e-3)
    for period in (2e-5, 1.01e-3):                   # less than one PWM period; 20.2 of them
        with pytest.raises(ValueError, match=r"^parameter 'pwm_hz' = 20000.0 is invalid: allowed a multiple of 1/Ts"):
            DRIVE.sub_periods(period)
    assert DRIVE.sub_periods(1e-3 * (1 + 1e-9)) == 20   # within rounding of the period's float


def test_the_quantities_of_drive_in_their_order():
    from arm_motor_drive.electrical import PERIOD_QUANTITIES
    assert PERIOD_QUANTITIES == ("i_ref", "i_mean", "i_end", "v_mean", "v_saturated_s", "energy_j", "copper_j")


def test_a_period_reports_its_command_and_starts_from_the_last_periods_current():
    d = ElectricalDrive([DRIVE] * 2, 1e-3)
    first = d.run([4.0, -2.0], [0.0, 0.0])
    assert first.i_ref.tolist() == [4.0, -2.0] and np.array_equal(d.current, first.i_end)
    second = d.run([4.0, -2.0], [0.0, 0.0])
    # on the command within the sampled loop's overshoot (0.1 %), without saturating; at rest V = R_a i
    assert np.allclose(second.i_mean, [4.0, -2.0], rtol=1e-3) and second.v_saturated_s.tolist() == [0.0, 0.0]
    assert np.allclose(second.v_mean, DRIVE.R_a * second.i_mean, rtol=1e-3)


def test_a_drive_of_the_drivers_configuration():
    from arm_motor_drive.electrical import drive_from_config
    from arm_common.parameters import validate
    from arm_motor_drive.parameters import DRIVER_PARAMETERS
    assert drive_from_config(validate(DRIVER_PARAMETERS, {})) is None
    c = validate(DRIVER_PARAMETERS, {"mode": "switching", "Ts": 2e-3, "V_s": 48.0, "R_a": 0.5, "motors": "a,b,c"})
    d = drive_from_config(c)
    assert d.drives == (ArmatureDrive(0.5, 0.002, 0.8, 48.0, 20_000.0, 1_000.0, switching=True),) * 3
    assert d.period == 2e-3 and d.n == [40] * 3
    assert d.current.tolist() == [0.0] * 3 and d.integrator.tolist() == [0.0] * 3
    assert not any(m.switching for m in drive_from_config({**c, "mode": "electrical"}).drives)


def test_a_drive_and_a_periods_result_are_immutable():
    import dataclasses
    with pytest.raises(dataclasses.FrozenInstanceError):
        DRIVE.R_a = 2.0
    result = ElectricalDrive([DRIVE], 1e-3).run([1.0], [0.0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.i_mean = np.zeros(1)


def test_a_segment_of_another_armature_matches_numerical_integration():
    drive = ArmatureDrive(R_a=0.5, L_a=0.004, k_b=0.8, V_s=400.0, pwm_hz=20_000.0, bandwidth_hz=1_000.0)
    i0, v, emf, s = -2.0, 30.0, 12.0, 3e-3
    sol = solve_ivp(lambda t, y: [(v - drive.R_a * y[0] - emf) / drive.L_a, y[0], y[0] ** 2],
                    (0, s), [i0, 0.0, 0.0], rtol=1e-12, atol=1e-12)
    assert np.allclose(segment(i0, v, emf, s, drive), sol.y[:, -1], rtol=1e-9, atol=1e-12)


def test_the_pwm_periods_may_be_off_a_whole_number_by_a_millionth_each():
    assert DRIVE.sub_periods((20 + 1e-5) / DRIVE.pwm_hz) == 20       # 0.5·10⁻⁶ per PWM period
    with pytest.raises(ValueError):
        DRIVE.sub_periods((20 + 3e-5) / DRIVE.pwm_hz)                 # 1.5·10⁻⁶ each
    assert DRIVE.sub_periods((1 + 0.5e-6) / DRIVE.pwm_hz) == 1
    with pytest.raises(ValueError):
        DRIVE.sub_periods((1 + 1.5e-6) / DRIVE.pwm_hz)


def test_the_integrator_holds_while_the_supply_saturates_even_for_a_small_error():
    """24 V against a back-EMF of 20 V (ω = 25 rad/s) pushes at most 4 A through 1 Ω: asked 4.5 A, the bridge
    stays at +V_s with an error that falls below 1 A, and the integrator never moves."""
    low = ArmatureDrive(**{**DRIVE.__dict__, "V_s": 24.0})
    d = ElectricalDrive([low], 1e-3)
    for _ in range(12):
        r = d.run([4.5], [25.0])
        assert r.v_saturated_s[0] == pytest.approx(1e-3) and d.integrator[0] == 0.0
    assert 0.5 < 4.5 - r.i_end[0] < 1.0


@pytest.mark.parametrize("demand", [1e4, -1e4])
def test_a_saturated_switching_bridge_applies_the_supply_for_the_whole_period(demand):
    """At a duty of 1 or 0 one pulse has no length: the bridge is at ±V_s throughout, as the averaged one."""
    averaged = ElectricalDrive([DRIVE], 1e-3)
    switching = ElectricalDrive([ArmatureDrive(**{**DRIVE.__dict__, "switching": True})], 1e-3)
    a, s = averaged.run([demand], [0.0]), switching.run([demand], [0.0])
    assert a.v_mean[0] == pytest.approx(np.sign(demand) * DRIVE.V_s, rel=1e-12)
    assert s.v_mean[0] == pytest.approx(a.v_mean[0], rel=1e-12)
    assert np.allclose([s.i_mean[0], s.i_end[0], s.energy_j[0]], [a.i_mean[0], a.i_end[0], a.energy_j[0]],
                       rtol=1e-12)
    if demand > 0:   # duty 1: the one pulse of the whole period is the averaged bridge's segment, to the bit
        assert (s.i_mean[0], s.i_end[0], s.energy_j[0], s.copper_j[0]) == \
            (a.i_mean[0], a.i_end[0], a.energy_j[0], a.copper_j[0])


def test_each_motor_has_its_own_armature_and_back_emf_at_steady_state():
    """Two motors of different R_a, L_a, k_b: at steady state each bridge gives V = R_a i + k_b ω of its own."""
    other = ArmatureDrive(R_a=0.25, L_a=0.01, k_b=0.05, V_s=400.0, pwm_hz=20_000.0, bandwidth_hz=500.0)
    d = ElectricalDrive([DRIVE, other], 1e-3)
    omega = np.array([100.0, 2000.0])
    for _ in range(40):
        r = d.run([5.0, -8.0], omega)
    assert np.allclose(r.i_mean, [5.0, -8.0], atol=1e-6)
    assert np.allclose(r.v_mean, [1.0 * 5.0 + 0.8 * 100.0, 0.25 * -8.0 + 0.05 * 2000.0], rtol=1e-6)
    assert np.allclose(r.copper_j, [1.0 * 25.0 * 1e-3, 0.25 * 64.0 * 1e-3], rtol=1e-5)


@pytest.mark.parametrize("switching", [False, True])
def test_the_motors_of_one_drive_run_as_each_would_alone(switching):
    """The motors share no electrical state: each motor's period equals that of a drive of its own, to the bit."""
    mode = {"switching": switching}
    first = ArmatureDrive(**{**DRIVE.__dict__, **mode})
    second = ArmatureDrive(R_a=3.0, L_a=0.02, k_b=0.1, V_s=48.0, pwm_hz=40_000.0, bandwidth_hz=2_000.0, **mode)
    both = ElectricalDrive([first, second], 1e-3)
    alone = [ElectricalDrive([first], 1e-3), ElectricalDrive([second], 1e-3)]
    assert both.n == [20, 40]
    for i_ref, omega in (([3.0, 30.0], [10.0, -200.0]), ([-6.0, 1.0], [0.0, 50.0])):
        r = both.run(i_ref, omega)
        for j, drive in enumerate(alone):
            own = drive.run([i_ref[j]], [omega[j]])
            assert [getattr(r, q)[j] for q in PERIOD_QUANTITIES] == [getattr(own, q)[0] for q in PERIOD_QUANTITIES]
    assert both.integrator.tolist() == [alone[0].integrator[0], alone[1].integrator[0]]


def test_a_drive_of_per_motor_parameters():
    from arm_motor_drive.electrical import drive_from_config
    from arm_common.parameters import validate
    from arm_motor_drive.parameters import DRIVER_PARAMETERS
    c = validate(DRIVER_PARAMETERS, {"mode": "electrical", "motors": "a,b", "motor_R_a": [0.5, 2.0],
                                     "motor_L_a": [0.001, 0.004], "motor_k_b": [0.1, 0.3], "V_s": 24.0})
    a, b = drive_from_config(c).drives
    assert (a.R_a, a.L_a, a.k_b, b.R_a, b.L_a, b.k_b) == (0.5, 0.001, 0.1, 2.0, 0.004, 0.3)
    assert a.V_s == b.V_s == 24.0 and not a.switching
    with pytest.raises(ValueError, match=r"^parameter 'motor_k_b' = \[0.1\] is invalid: allowed 2 values"):
        drive_from_config({**c, "motor_k_b": [0.1]})
