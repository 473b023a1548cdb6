"""rpp (docs/rpp.md): joint models, forward kinematics, PID forms and conversions, discrete PID, LQR gains, step runs."""
import math

import numpy as np
import pytest
import scipy.signal as sig
from scipy.integrate import solve_ivp

from arm_control.rpp.pid_forms import (
    FORMS, TABLE2_GAINS, DiscretePid, PidGains, parallel_to_series, pid_tf, printed_parallel_gains,
    printed_parallel_tf, printed_parallel_to_series, printed_series_gains, printed_series_tf,
    series_to_parallel, textbook_parallel_gains, textbook_parallel_tf, textbook_series_gains,
    textbook_series_tf)
from arm_analysis.rpp.experiment import PID_FORM_OF, make_law, simulate_step
from arm_control.rpp.lqr import (
    PUBLISHED_GAINS, equilibrium, implied_control_weight, lqr_gain, printed_weights, published_tracker,
    relative_gain_error, reproducing_weights)
from arm_analysis.step_metrics import step_metrics
from arm_models.rpp.model import (
    JOINT_NAMES, TRANSFER_FUNCTIONS, RppParams, RppPlant, forward_kinematics, joint_matrices,
    printed_forward_kinematics)

TEST_POINTS = np.array([0.3 + 0.7j, -1.1 + 2.0j, 2.5 - 0.4j, 0.05j + 4.0])


def frequency_response(a, b, s):
    """First state's response e1ᵀ (sI − A)⁻¹ B at complex s."""
    return np.linalg.solve(s * np.eye(a.shape[0]) - a, b)[0]


def closed_loop_step(controller_tf, plant_tf, t):
    """Unit-reference step of C G/(1 + C G), continuous time."""
    (cn, cd), (gn, gd) = controller_tf, plant_tf
    ln, ld = np.polymul(cn, gn), np.polymul(cd, gd)
    return sig.step((ln, np.polyadd(ld, ln)), T=t)[1]


def same_ratio(tf_a, tf_b):
    """num_a/den_a == num_b/den_b as polynomials (cross-multiplied)."""
    (na, da), (nb, db) = tf_a, tf_b
    left, right = np.polymul(na, db), np.polymul(nb, da)
    return np.allclose(np.trim_zeros(left, "f"), np.trim_zeros(right, "f"), rtol=1e-12, atol=1e-12)


# --- joint models ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_transfer_function_model_realises_eqs_20_to_22(joint):
    a, b = joint_matrices("transfer_function", joint)
    num, den = TRANSFER_FUNCTIONS[joint]
    for s in TEST_POINTS:
        assert frequency_response(a, b, s) == pytest.approx(np.polyval(num, s) / np.polyval(den, s), rel=1e-12)


def test_printed_state_space_is_not_a_realisation_of_the_transfer_functions():
    printed = {  # the transfer functions u → x[0] stated in rpp_model's docstring
        # 0.5833 = 0.3·2.5 − 0.1·1.667
        "joint1": lambda s: (-0.1 * s ** 2 - (0.75 - 0.1667)) / (s * (s + 100) * (s ** 2 - 1.667)),
        "joint2": lambda s: -24.513 / s ** 2,
        "joint3": lambda s: (1 - 2.5 * s ** 2) / (s ** 4 - 0.2),
    }
    for joint in JOINT_NAMES:
        a, b = joint_matrices("printed_state_space", joint)
        num, den = TRANSFER_FUNCTIONS[joint]
        for s in TEST_POINTS:
            h = frequency_response(a, b, s)
            assert h == pytest.approx(printed[joint](s), rel=1e-9)
            assert abs(h - np.polyval(num, s) / np.polyval(den, s)) > 1e-2


def test_published_lqr_gains_destabilise_the_joint2_transfer_function():
    a, b = joint_matrices("transfer_function", "joint2")
    assert max(np.linalg.eigvals(a - np.outer(b, PUBLISHED_GAINS["joint2"])).real) > 0


def test_joint1_transfer_function_is_open_loop_unstable():
    assert max(np.roots(TRANSFER_FUNCTIONS["joint1"][1]).real) > 0


@pytest.mark.parametrize("model, n_states", [("transfer_function", 6), ("printed_state_space", 10)])
def test_plant_step_is_the_exact_zero_order_hold_solution(model, n_states):
    plant = RppPlant(RppParams(model=model))
    assert plant.n_states == n_states and plant.n_inputs == 3
    rng = np.random.default_rng(3)
    x0, u = rng.normal(size=n_states), np.array([1.5, -2.0, 0.7])
    dt = 0.05
    ref = solve_ivp(lambda _, x: plant.derivative(x, u), (0, dt), x0, method="DOP853", rtol=1e-12, atol=1e-12)
    assert plant.step(x0, u, dt) == pytest.approx(ref.y[:, -1], rel=1e-9, abs=1e-11)


def test_plant_output_and_velocity_pick_each_joint():
    plant = RppPlant(RppParams(model="printed_state_space"))
    x = np.arange(plant.n_states, dtype=float)
    assert plant.output(x).tolist() == [0.0, 4.0, 6.0]
    assert plant.velocity(x).tolist() == [1.0, 5.0, 7.0]
    assert plant.output(plant.initial_state()).tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError):
        plant.step(x, [1.0, 2.0], 0.01)
    with pytest.raises(ValueError):
        RppParams(model="coupled")


# --- forward kinematics ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("q", [(0.0, 0.0, 0.0), (0.7, 0.2, 0.3), (-2.0, -0.1, 0.55)])
def test_forward_kinematics_follows_dh_table_1(q):
    theta1, d2, d3 = q
    expected = [0.11 * math.cos(theta1) - d3 * math.sin(theta1),
                0.11 * math.sin(theta1) + d3 * math.cos(theta1),
                0.245 + d2]
    assert forward_kinematics(q) == pytest.approx(expected, abs=1e-12)


def test_printed_eq_1_disagrees_with_the_dh_table():
    q = (0.7, 0.2, 0.3)
    dh, printed = forward_kinematics(q), printed_forward_kinematics(q)
    assert dh[2] == pytest.approx(printed[2])
    assert np.hypot(*dh[:2]) == pytest.approx(math.hypot(0.11, 0.3))  # a2 across the radial direction
    assert np.hypot(*printed[:2]) == pytest.approx(0.3 + 0.35)  # eq 1: 0.35 along it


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

@pytest.mark.parametrize("joint", JOINT_NAMES)
@pytest.mark.parametrize("controller", ["pid_parallel", "pid_interactive"])
def test_discrete_pid_loop_matches_the_continuous_closed_loop(joint, controller):
    """Sampled loop (dt = 1 ms, ZOH) vs C G/(1 + C G): the ZOH's half-sample delay makes the gap O(dt).

    Tolerances, in % of the step of 10: 0.75 % against the same law in continuous time (derivative filter
    included), 1.5 % against the ideal PID of the source; halving dt about halves the first gap.
    """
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


def test_default_derivative_filter_leaves_the_ideal_responses_within_1_percent():
    t = np.linspace(0.0, 20.0, 20001)
    for joint in JOINT_NAMES:
        for form in FORMS.values():
            gains = form(*TABLE2_GAINS[joint])
            filtered = closed_loop_step(pid_tf(gains, DiscretePid(gains).n), TRANSFER_FUNCTIONS[joint], t)
            ideal = closed_loop_step(pid_tf(gains), TRANSFER_FUNCTIONS[joint], t)
            assert np.max(np.abs(filtered - ideal)) < 0.01


def test_discrete_pid_terms():
    dt = 0.01
    pid = DiscretePid(PidGains(kp=2.0, ki=3.0, kd=0.5), n=math.inf)
    assert pid.update(1.0, dt) == pytest.approx(2.0 + 0.5 / dt)  # P + derivative kick, integral still 0
    assert pid.update(1.0, dt) == pytest.approx(2.0 + 3.0 * dt)  # integral of the first sample
    pid.reset()
    assert pid.update(0.0, dt) == 0.0


def test_output_limit_and_anti_windup():
    """Joint 2, textbook parallel PID (integral gain K/Ti = 5), |u| ≤ 20.

    The output is clamped in every mode; conditional integration cuts the windup overshoot; back-calculation
    also removes it, but it unloads the derivative kick's saturation into the integral and rises far slower —
    the reason conditional integration is the default.
    """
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


def test_no_limit_means_anti_windup_is_irrelevant():
    gains = printed_series_gains(*TABLE2_GAINS["joint1"])
    a = DiscretePid(gains, anti_windup="back_calculation", tracking_time=0.01)
    b = DiscretePid(gains, anti_windup="none")
    errors = np.sin(np.linspace(0, 5, 200))
    assert [a.update(e, 0.01) for e in errors] == [b.update(e, 0.01) for e in errors]


# --- LQR ---------------------------------------------------------------------------------------------------------

def matches_published(k, published):
    """Within 0.1 %, or within the rounding of the printed value (4 decimals, as the source prints them)."""
    k, published = np.asarray(k), np.asarray(published)
    return bool(np.all((relative_gain_error(k, published) <= 1e-3) | (np.abs(k - published) <= 0.5e-4)))


def test_printed_weights_reproduce_joint_3_only():
    assert np.max(relative_gain_error(lqr_gain("joint3", *printed_weights("joint3")), PUBLISHED_GAINS["joint3"])) \
        < 1e-5
    for joint in ("joint1", "joint2"):
        assert np.max(relative_gain_error(lqr_gain(joint, *printed_weights(joint)), PUBLISHED_GAINS[joint])) > 1.0


@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_reproducing_weights_give_the_published_gains(joint):
    k = lqr_gain(joint, *reproducing_weights(joint))
    assert matches_published(k, PUBLISHED_GAINS[joint])
    # Every entry but joint 2's first is within 0.1 %; that one, −0.0141, is −0.014142 rounded to 4 decimals.
    errors = relative_gain_error(k, PUBLISHED_GAINS[joint])
    within = errors <= 1e-3
    if joint == "joint2":
        assert within.tolist() == [False, True] and round(k[0], 4) == PUBLISHED_GAINS[joint][0]
    else:
        assert within.all()


def test_the_position_gain_fixes_r_for_joints_1_and_2():
    """A's first column is zero ⇒ k1 = ±√(Q11/R): the published k1 implies R ≈ 10⁴ (to its printed digits)."""
    for joint in ("joint1", "joint2"):
        q, _ = printed_weights(joint)
        for r in (7.0, 300.0, 1e4):
            assert abs(lqr_gain(joint, q, r)[0]) == pytest.approx(math.sqrt(q[0, 0] / r), rel=1e-6)
        k1 = abs(PUBLISHED_GAINS[joint][0])
        lo = implied_control_weight(q[0, 0], k1 + 0.5e-4)
        hi = implied_control_weight(q[0, 0], k1 - 0.5e-4)
        assert lo <= 1e4 <= hi
        assert reproducing_weights(joint)[1] == 1e4


def test_joint1_last_digits_point_to_a43_of_5_over_3():
    """With A[3, 2] = 5/3 (printed 1.667) joint 1's gains round to the published four decimals exactly."""
    import control

    a, b = joint_matrices("printed_state_space", "joint1")
    a[3, 2] = 5.0 / 3.0
    q, r = reproducing_weights("joint1")
    k = np.asarray(control.lqr(a, b.reshape(-1, 1), q, r)[0]).ravel()
    assert np.round(k, 4).tolist() == list(PUBLISHED_GAINS["joint1"])


@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_tracker_equilibrium_and_stability(joint):
    a, b = joint_matrices("printed_state_space", joint)
    x_r, u_r = equilibrium(a, b, 10.0)
    assert x_r[0] == 10.0
    assert a @ x_r + b * u_r == pytest.approx(np.zeros(len(b)), abs=1e-12)
    assert np.all(published_tracker(joint).closed_loop_poles().real < 0)


def test_joint1_lqr_position_pole_is_nearly_zero():
    """The published joint-1 gains leave a closed-loop pole at ≈ −3.5e-5 1/s: the position barely moves in 60 s."""
    slowest = max(published_tracker("joint1").closed_loop_poles().real)
    assert -1e-4 < slowest < 0
    t, y, _ = simulate_step(1, "lqr", 60.0, 1e-2)
    assert y[-1] < 0.05


@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_sampled_lqr_loop_matches_continuous_state_feedback(joint):
    tracker = published_tracker(joint)
    a, b = tracker.a, tracker.b
    x_r, u_r = equilibrium(a, b, 10.0)
    t, y, u = simulate_step(joint, "lqr", 20.0, 1e-3)
    # Continuous: ẋ = (A − B k)(x − x_r), x(0) = 0.
    acl = a - np.outer(b, tracker.k)
    ref = solve_ivp(lambda _, x: acl @ (x - x_r), (0, t[-1]), np.zeros(len(b)), t_eval=t, rtol=1e-10, atol=1e-10)
    assert np.max(np.abs(y - ref.y[0])) < 0.01  # 0.1 % of the step
    assert u[0] == pytest.approx(u_r + tracker.k @ x_r)


# --- experiment --------------------------------------------------------------------------------------------------

def test_simulate_step_shapes_and_rest_start():
    t, y, u = simulate_step("joint3", "pid_parallel", 1.0, 0.01)
    assert t.shape == y.shape == u.shape == (101,)
    assert y[0] == 0.0 and t[-1] == pytest.approx(1.0)
    with pytest.raises(ValueError):
        simulate_step(4, "pid_parallel", 1.0, 0.01)
    with pytest.raises(ValueError):
        make_law("joint1", "fuzzy")


@pytest.mark.parametrize("controller", ["pid_parallel", "pid_interactive"])
def test_pid_forms_cannot_run_on_the_printed_joint2_model(controller):
    """−24.513/s² reverses the sign of the loop: the Table 2 PIDs are unstable on it."""
    gains = FORMS[PID_FORM_OF[controller]](*TABLE2_GAINS["joint2"])
    cn, cd = pid_tf(gains)
    characteristic = np.polyadd(np.polymul(cd, [1.0, 0.0, 0.0]), np.polymul(cn, [-24.513]))
    assert max(np.roots(characteristic).real) > 0
    t, y, _ = simulate_step("joint2", controller, 0.5, 1e-3, model="printed_state_space")
    assert y[-1] < -10.0  # runs away from the reference +10
