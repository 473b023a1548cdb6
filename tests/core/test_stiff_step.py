"""The policy-mode integration equals a monolithic continuous closed loop (Radau on the whole run)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arm_common.motor_law import MotorLaw
from arm_control.flex2 import gains as fg
from arm_control.flex2.references import reference
from arm_models.flex2 import model as fm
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


def test_current_limit_clips_the_executed_law():
    law = MotorLaw(current=np.zeros(2), gain=np.ones((2, 8)) * 1e6, reference=np.ones(8),
                   reference_rate=np.zeros(8), current_limit=50.0)
    assert np.all(law.current_at(np.zeros(8), 0.0) == 50.0)
    assert law.saturated(np.zeros(8), 0.0).all()
