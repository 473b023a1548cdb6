"""The exponential stepper (arm_sim.stiff_step): exact on linear plants, clipped laws, the compiled kernel's
contract, φ's refreshes, and the policy-mode integration equal to a monolithic continuous closed loop (Radau
on the whole run; the slow cases last, so that a failing quick one stops the run first)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arm_common.motor_law import MotorLaw
from arm_flex2 import gains as fg
from arm_flex2.references import reference
from arm_flex2 import model as fm
from arm_sim.stiff_step import ExponentialStepper, phi_functions

HORIZON = 3.0


def continuous_closed_loop(p, K, kind, t_end):
    """ẋ = f(x, K(x̃(t) − x)) with the exact reference, in deviation coordinates (angles grow unbounded)."""
    B = fm.input_matrix(p)

    def rhs(t, e):
        x_ref, rate = reference(kind, t)
        return fm.derivative(p, e + x_ref, K @ (-e)) - rate

    def jac(t, e):
        return fm.jacobian(p, e + reference(kind, t)[0]) - B @ K

    e0 = -reference(kind, 0.0)[0]
    return solve_ivp(rhs, (0, t_end), e0, method="Radau", rtol=1e-10, atol=1e-13, jac=jac, dense_output=True)


def policy_loop(p, K, kind, t_end, Ts=1e-3, substeps=10):
    stepper = ExponentialStepper(lambda x, U: fm.derivative(p, x, U), lambda x: fm.jacobian(p, x),
                                 fm.input_matrix(p), Ts, substeps)
    x = np.zeros(8)
    n = int(round(t_end / Ts))
    out = [x]
    for k in range(n):
        x_ref, rate = reference(kind, k * Ts)
        x = stepper.step(x, MotorLaw(current=np.zeros(2), gain=K, reference=x_ref, reference_rate=rate))
        out.append(x)
    return np.arange(n + 1) * Ts, np.array(out)


def test_phi_functions_match_their_definitions_for_an_invertible_matrix():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(4, 4)) - 3 * np.eye(4)
    from scipy.linalg import expm
    phi1, phi2 = phi_functions(A)
    E = expm(A)
    assert np.allclose(phi1, np.linalg.solve(A, E - np.eye(4)))
    assert np.allclose(phi2, np.linalg.solve(A, phi1 - np.eye(4)))


def test_exponential_step_is_exact_for_a_stiff_linear_system_with_a_ramp_reference():
    """ẋ = A x + B K (r0 + v τ − x): one step with one sub-step is exact (the −1e6 mode included)."""
    A = np.array([[0.0, 1.0], [-1.0, -1e6]])
    B = np.array([[0.0], [1e6]])
    K = np.array([[2.0, 0.5]])
    law = MotorLaw(current=np.zeros(1), gain=K, reference=np.array([1.0, 0.0]),
                   reference_rate=np.array([0.3, 0.0]))
    stepper = ExponentialStepper(lambda x, U: A @ x + B @ U, lambda x: A, B, 1e-2, 1)
    x1 = stepper.step(np.zeros(2), law)
    ref = solve_ivp(lambda t, x: A @ x + B @ (K @ (law.reference + law.reference_rate * t - x)),
                    (0, 1e-2), np.zeros(2), method="Radau", rtol=1e-12, atol=1e-14)
    assert np.allclose(x1, ref.y[:, -1], rtol=1e-7, atol=1e-12)


# A stiff linear plant of two states and one input: ẋ = A x + B U (the exponential step is exact for it).
A2 = np.array([[0.0, 1.0], [-4.0, -2e3]])
B2 = np.array([[0.0], [2e3]])


def linear_stepper(substeps=4, kernel=None, tolerance=1e-3, period=1e-2):
    return ExponentialStepper(lambda x, U: A2 @ x + B2 @ U, lambda x: A2, B2, period, substeps, tolerance, kernel)


def ramp_law(rate=0.3, limit=math.inf):
    return MotorLaw(current=np.array([0.1]), gain=np.array([[2.0, 0.01]]), reference=np.array([1.0, 0.0]),
                    reference_rate=np.array([rate, 0.0]), current_limit=limit)


def test_a_period_or_a_substep_count_that_cannot_be_integrated_is_refused():
    for period, substeps in ((0.0, 1), (-1e-3, 1), (1e-3, 0)):
        with pytest.raises(ValueError, match=r"^period must be > 0 and substeps >= 1$"):
            linear_stepper(substeps, period=period)


def test_the_step_of_a_linear_plant_is_exact_whatever_the_sub_steps():
    law = ramp_law()
    exact = solve_ivp(lambda t, x: A2 @ x + B2 @ law.current_at(x, t), (0, 1e-2), [0.2, 0.0], method="Radau",
                      rtol=1e-12, atol=1e-14).y[:, -1]
    for substeps in (1, 3, 10):
        assert np.allclose(linear_stepper(substeps).step(np.array([0.2, 0.0]), law), exact, rtol=1e-8, atol=1e-12)


def test_a_zoh_law_is_the_held_current_with_no_feedback_in_the_jacobian():
    held = MotorLaw(current=np.array([0.5]))
    exact = solve_ivp(lambda t, x: A2 @ x + B2 @ held.current, (0, 1e-2), [0.0, 0.0], method="Radau",
                      rtol=1e-12, atol=1e-14).y[:, -1]
    assert np.allclose(linear_stepper(3).step(np.zeros(2), held), exact, rtol=1e-8, atol=1e-12)


def test_a_limited_law_is_clipped_at_each_sub_step_and_its_saturated_input_is_open():
    law = ramp_law(limit=0.5)                        # 0.1 + 2·(1 − 0) = 2.1 A wanted: clipped to 0.5 A
    x = linear_stepper(10).step(np.zeros(2), law)
    held = linear_stepper(10).step(np.zeros(2), MotorLaw(current=np.array([0.5])))
    assert np.allclose(x, held, rtol=1e-12, atol=1e-15)


def python_kernel(calls):
    """The compiled kernel's contract in plain Python, for the linear plant: the same sub-steps and the same
    arithmetic as the stepper's own loop (φ never refreshed: W is constant)."""
    def kernel(z, taus, h, phi1, phi2, point, tolerance, current, gain, reference, rate, feedback, ramp_direction):
        calls.append(dict(taus=taus.copy(), h=h, tolerance=tolerance, current=current, gain=gain,
                          feedback=feedback, ramp_direction=ramp_direction, point=point.copy()))
        ramp = None if ramp_direction is None else h * h * (phi2 @ ramp_direction)
        for tau in taus:
            U = current if gain is None else current + gain @ (reference + rate * tau - z)
            z[:] = z + h * (phi1 @ (A2 @ z + B2 @ U))
            if ramp is not None:
                z[:] = z + ramp
        return phi1, phi2, 2
    return kernel


def test_an_unlimited_law_runs_in_the_kernel_with_the_loops_own_arguments():
    calls = []
    law = ramp_law()
    stepper = linear_stepper(4, kernel=python_kernel(calls), tolerance=5e-4)
    x = stepper.step(np.array([0.2, 0.0]), law)
    assert np.array_equal(x, linear_stepper(4).step(np.array([0.2, 0.0]), law))   # the same doubles
    (call,) = calls
    assert call["taus"].tolist() == [0.0, 2.5e-3, 5e-3, 7.5e-3] and call["h"] == 2.5e-3 and call["tolerance"] == 5e-4
    assert np.array_equal(call["feedback"], B2 @ law.gain) and np.array_equal(call["ramp_direction"],
                                                                            B2 @ (law.gain @ law.reference_rate))
    assert call["point"].tolist() == [0.2, 0.0] and call["current"].dtype == float
    assert stepper.jacobian_updates == 1 + 2                  # its own first refresh, and the kernel's count


def test_the_kernel_gets_no_ramp_for_a_still_reference_and_no_feedback_for_a_zoh_law():
    calls = []
    stepper = linear_stepper(2, kernel=python_kernel(calls))
    stepper.step(np.zeros(2), ramp_law(rate=0.0))
    stepper.step(np.zeros(2), MotorLaw(current=np.array([0.5])))
    assert calls[0]["ramp_direction"] is None and np.array_equal(calls[0]["feedback"], B2 @ ramp_law().gain)
    assert calls[1]["ramp_direction"] is None and calls[1]["feedback"] is None and calls[1]["gain"] is None


def test_a_limited_law_never_runs_in_the_kernel():
    calls = []
    linear_stepper(2, kernel=python_kernel(calls)).step(np.zeros(2), ramp_law(limit=0.5))
    assert calls == []


def test_phi_is_refreshed_for_a_new_gain_or_a_drifted_state_and_reused_otherwise():
    # A nonlinear plant, ẋ = (x2, −sin x1 − x2 + U): its Jacobian moves with x1.
    f = lambda x, U: np.array([x[1], -np.sin(x[0]) - x[1] + U[0]])
    jac = lambda x: np.array([[0.0, 1.0], [-np.cos(x[0]), -1.0]])
    B = np.array([[0.0], [1.0]])
    law = MotorLaw(current=np.zeros(1), gain=np.array([[1.0, 0.0]]), reference=np.zeros(2),
                   reference_rate=np.zeros(2))
    still = ExponentialStepper(f, jac, B, 1e-2, 5, refresh_tolerance=1.0)
    still.step(np.zeros(2), law)
    still.step(np.zeros(2), law)
    assert still.jacobian_updates == 1                        # at rest: one refresh serves every sub-step
    still.step(np.zeros(2), MotorLaw(law.current, np.array([[2.0, 0.0]]), law.reference, law.reference_rate))
    assert still.jacobian_updates == 2                        # a new gain: B K changed
    moving = ExponentialStepper(f, jac, B, 1e-2, 5, refresh_tolerance=1e-6)
    moving.step(np.array([0.5, 3.0]), law)                    # |Δx| ≈ 6·10⁻³ per sub-step
    assert moving.jacobian_updates == 5
    coarse = ExponentialStepper(f, jac, B, 1e-2, 5, refresh_tolerance=1e-2)
    coarse.step(np.array([0.5, 3.0]), law)
    assert coarse.jacobian_updates == 3                       # every other sub-step drifts past 10⁻²


def test_the_kernel_reuses_phi_for_the_same_gain_and_gets_the_new_feedback_for_a_new_one():
    calls = []
    stepper = linear_stepper(2, kernel=python_kernel(calls))
    stepper.step(np.zeros(2), ramp_law())
    stepper.step(np.zeros(2), ramp_law())
    assert stepper.jacobian_updates == 1 + 2 + 2                  # one refresh of its own, for the first gain
    other = MotorLaw(current=np.zeros(1), gain=np.array([[5.0, 0.0]]), reference=np.zeros(2),
                     reference_rate=np.zeros(2))
    stepper.step(np.zeros(2), other)
    assert stepper.jacobian_updates == 2 + 2 + 2 + 2 and np.array_equal(calls[2]["feedback"], B2 @ other.gain)


def drifting(tolerance, substeps=4, **kw):
    """ẋ = (2, 0) with a zero Jacobian: every sub-step of h = 0.25 s moves x1 by exactly 0.5."""
    return ExponentialStepper(lambda x, U: np.array([2.0, 0.0]), lambda x: np.zeros((2, 2)), np.zeros((2, 1)),
                              1.0, substeps, tolerance, **kw)


def test_phi_is_refreshed_at_a_drift_beyond_the_tolerance_and_not_at_one_of_exactly_it():
    zoh = MotorLaw(current=np.zeros(1))
    exactly = drifting(0.5)
    exactly.step(np.zeros(2), zoh)
    assert exactly.jacobian_updates == 2                         # at 0, and at 1.0 from it: 0.5 is not more
    beyond = drifting(0.5 / 1.05)                                 # |Δx|∞ 5 % beyond, |Δx|₂ within 1.12 of it
    beyond.step(np.zeros(2), zoh)
    assert beyond.jacobian_updates == 4


def test_the_default_tolerance_is_a_thousandth():
    stepper = ExponentialStepper(lambda x, U: np.array([2e-3, 0.0]), lambda x: np.zeros((2, 2)), np.zeros((2, 1)),
                                 1.0, 4)                           # 5·10⁻⁴ per sub-step: a refresh every other
    stepper.step(np.zeros(2), MotorLaw(current=np.zeros(1)))
    assert stepper.jacobian_updates == 2


@pytest.mark.parametrize("kind,L2,horizon", [("point", 0.8, 20.0), ("rotating", 0.05, HORIZON)])
def test_policy_steps_equal_the_continuous_closed_loop(kind, L2, horizon):
    """Position errors over the last second within 0.1 % (point: the tables' window at 20 s; in its
    transient, t ≈ 2–3 s, 10 sub-steps of 0.1 ms are 0.24 % off and 100 sub-steps 1e-5)."""
    p = fm.Flex2Params(variant="published", L2=L2)
    K = fg.PUBLISHED_K
    t, X = policy_loop(p, K, kind, horizon)
    sol = continuous_closed_loop(p, K, kind, horizon)
    window = t >= horizon - 1.0
    E_policy = X[window] - np.array([reference(kind, tk)[0] for tk in t[window]])
    E_exact = sol.sol(t[window]).T
    for col in (0, 2, 4, 6):     # position errors: what the tables compare
        scale = np.max(np.abs(E_exact[:, col]))
        assert np.max(np.abs(E_policy[:, col] - E_exact[:, col])) < 1e-3 * scale
