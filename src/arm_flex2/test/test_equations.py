"""flex2's equations on scalars (arm_flex2.equations), in plain CPython, against an independent evaluation of the
model as docs/flex2-model.md writes it: the mass matrix of eq 2.43, the Coriolis vector from the Lagrangian,
G = ∂V/∂θ of eq 2.40, the spring of eq 2.46 and the motors of eq 2.47, in matrix form; the published variant
with the printed P signs and the printed motor row. The compiled kernel runs these very functions
(arm_flex2.kernel, tested against them in test_kernel.py)."""
import math

import numpy as np
import pytest

from arm_flex2 import equations
from arm_flex2.model import Flex2Params

# Unequal masses, links and friction, so that no product of parameters can stand in for another.
ARM = dict(m1=1.3, m2=0.7, L1=0.9, L2=0.6, g=9.7, k_t=0.85, k_s=430.0, b_s=480.0, k_a=5.5, b_v=0.03, J=3e-4)
RNG = np.random.default_rng(7)
SCALE = np.array([2.0, 5.0, 2.0, 5.0, 2.0, 50.0, 2.0, 50.0])


def mass_matrix(p, th2):
    """Eq 2.43: point masses at the link ends, θ2 relative to link 1."""
    c2 = math.cos(th2)
    m11 = (p.m1 + p.m2) * p.L1 ** 2 + p.m2 * p.L2 ** 2 + 2 * p.m2 * p.L1 * p.L2 * c2
    m12 = p.m2 * p.L2 ** 2 + p.m2 * p.L1 * p.L2 * c2
    return np.array([[m11, m12], [m12, p.m2 * p.L2 ** 2]])


def mass_matrix_slope(p, th2):
    """∂M/∂θ2 (M does not depend on θ1)."""
    return -p.m2 * p.L1 * p.L2 * math.sin(th2) * np.array([[2.0, 1.0], [1.0, 0.0]])


def coriolis(p, th2, dth):
    """h = Ṁ θ̇ − ½ ∂(θ̇ᵀ M θ̇)/∂θ, from the Lagrangian."""
    dM = mass_matrix_slope(p, th2)
    return dM @ dth * dth[1] - 0.5 * np.array([0.0, dth @ dM @ dth])


def gravity(p, th1, th2):
    """G = ∂V/∂θ of V = m1 g L1 cos θ1 + m2 g (L1 cos θ1 + L2 cos(θ1 + θ2)) (eq 2.40)."""
    s12 = math.sin(th1 + th2)
    return np.array([-(p.m1 + p.m2) * p.g * p.L1 * math.sin(th1) - p.m2 * p.g * p.L2 * s12,
                     -p.m2 * p.g * p.L2 * s12])


def link_operator(p, th2):
    """P: M⁻¹ (physical) or the printed signs −[[m22, m21], [m12, m11]]/det M (published)."""
    M = mass_matrix(p, th2)
    if p.variant == "physical":
        return np.linalg.inv(M)
    return -np.array([[M[1, 1], M[1, 0]], [M[0, 1], M[0, 0]]]) / np.linalg.det(M)


def f_independent(p, x, U):
    """ẋ of the model in matrix form (the reference evaluation of this file)."""
    th, dth, thM, dthM = x[[0, 2]], x[[1, 3]], x[[4, 6]], x[[5, 7]]
    tau_s = p.b_s * (dthM - dth) + p.k_s * (thM - th)                      # eq 2.46
    ddth = link_operator(p, th[1]) @ (tau_s - p.k_a * dth - coriolis(p, th[1], dth) - gravity(p, *th))
    # The printed motor row (−k_s x1, −k_s x3): the motor's spring sees θM + θ.
    seen = thM + th if p.variant == "published" else thM - th
    ddthM = (p.k_t * np.asarray(U) - p.b_v * dthM - p.b_s * (dthM - dth) - p.k_s * seen) / p.J   # eq 2.47
    return np.array([dth[0], ddth[0], dth[1], ddth[1], dthM[0], ddthM[0], dthM[1], ddthM[1]])


def rates(p, x, U):
    return equations.rates(equations.constants(p).tolist(), list(x), list(U))


def test_the_independent_mass_slope_is_the_derivative_of_the_mass_matrix():
    p, h = Flex2Params(**ARM), 1e-6
    for th2 in (0.0, 0.4, 2.0):
        numeric = (mass_matrix(p, th2 + h) - mass_matrix(p, th2 - h)) / (2 * h)
        assert np.allclose(mass_matrix_slope(p, th2), numeric, atol=1e-8)


def test_the_independent_gravity_is_the_gradient_of_the_potential():
    p, h = Flex2Params(**ARM), 1e-6

    def V(th1, th2):
        return p.m1 * p.g * p.L1 * math.cos(th1) + p.m2 * p.g * (p.L1 * math.cos(th1) + p.L2 * math.cos(th1 + th2))
    th1, th2 = 0.7, -1.9
    numeric = [(V(th1 + h, th2) - V(th1 - h, th2)) / (2 * h), (V(th1, th2 + h) - V(th1, th2 - h)) / (2 * h)]
    assert np.allclose(gravity(p, th1, th2), numeric, rtol=1e-8)


@pytest.mark.parametrize("variant", ["published", "physical"])
@pytest.mark.parametrize("arm", [ARM, {}], ids=["unequal", "table2"])
def test_the_rates_are_the_models_equations(variant, arm):
    p = Flex2Params(variant=variant, **arm)
    for _ in range(40):
        x, U = RNG.normal(size=8) * SCALE, RNG.normal(size=2) * 30
        ours, reference = np.array(rates(p, x, U)), f_independent(p, x, U)
        # The largest term of a row sets its rounding (the spring and damper terms are ~1e6 on the motors).
        assert np.allclose(ours, reference, rtol=1e-9, atol=1e-9 * np.abs(reference).max())


def test_the_variants_differ_in_the_link_operators_signs_and_the_motors_spring():
    x, U = RNG.normal(size=8) * SCALE, np.array([3.0, -4.0])
    published, physical = (np.array(rates(Flex2Params(variant=v, **ARM), x, U)) for v in ("published", "physical"))
    assert np.array_equal(published[[0, 2, 4, 6]], physical[[0, 2, 4, 6]])
    # The motor rows differ by the spring's 2 k_s θ / J alone.
    p = Flex2Params(**ARM)
    assert np.allclose(physical[[5, 7]] - published[[5, 7]], 2 * p.k_s * x[[0, 2]] / p.J, rtol=1e-9)


def test_the_constants_are_the_parameters_products_and_the_variants_signs():
    p = Flex2Params(variant="published", **ARM)
    c = equations.constants(p)
    m22 = 0.7 * 0.6 * 0.6
    expected = [m22, 0.7 * 0.9 * 0.6, (1.3 + 0.7) * 0.9 * 0.9 + m22, 2 * 0.7 * 0.9 * 0.6, -0.7 * 9.7 * 0.6,
                -(1.3 + 0.7) * 9.7 * 0.9, -1.0, -1.0, 480.0, 430.0, 5.5, 0.85, 0.03, 3e-4]
    assert np.allclose(c, expected, rtol=1e-15) and c.shape == (14,)
    physical = equations.constants(p.with_(variant="physical"))
    assert np.array_equal(physical[[6, 7]], [1.0, 1.0]) and np.array_equal(physical[:6], c[:6])


def column_by_column(p, x, eps):
    """∂f/∂x at U = 0 as documented: column j = (f(x + δ_j e_j) − f(x − δ_j e_j)) / (2 δ_j),
    δ_j = eps·max(1, |x_j|)."""
    A = np.empty((8, 8))
    for j in range(8):
        step = np.zeros(8)
        step[j] = eps * max(1.0, abs(x[j]))
        A[:, j] = (np.array(rates(p, x + step, [0.0, 0.0])) - np.array(rates(p, x - step, [0.0, 0.0]))) / (2 * step[j])
    return A


@pytest.mark.parametrize("variant", ["published", "physical"])
def test_the_jacobian_is_its_documented_central_difference_bit_for_bit(variant):
    p = Flex2Params(variant=variant, **ARM)
    c = equations.constants(p)
    # Entries below, at and above 1 in magnitude, so that δ_j = eps·max(1, |x_j|) takes both branches.
    x = np.array([0.4, -3.0, 1.1, 0.5, -1.0, 20.0, 1.2, -0.2])
    for eps in (1e-7, 1e-5):
        assert np.array_equal(equations.jacobian(c, x, eps), column_by_column(p, x, eps))


def test_the_jacobian_is_the_linearisation_of_the_equations():
    """Far from rounding: the central difference agrees with the spring's exact entries ±k_s/J, ±k_s·P."""
    p = Flex2Params(variant="physical", **ARM)
    x = np.array([0.3, 0.0, 0.9, 0.0, 0.35, 0.0, 0.95, 0.0])
    A = equations.jacobian(equations.constants(p), x, 1e-7)
    assert A[5, 4] == pytest.approx(-p.k_s / p.J, rel=1e-6) and A[7, 2] == pytest.approx(p.k_s / p.J, rel=1e-6)
    assert np.allclose(A[np.ix_([1, 3], [4, 6])], p.k_s * np.linalg.inv(mass_matrix(p, x[2])), rtol=1e-6)


def substeps_by_hand(p, z, j, taus, h, phi1, ramp, point, tolerance, current, gain=None, reference=None, rate=None):
    """The sub-step loop as equations.substeps documents it, one sub-step at a time."""
    z = z.copy()
    while j < len(taus):
        d = np.abs(z - point)
        if not np.isnan(d).any() and d.max() > tolerance:
            return j, z
        U = current if gain is None else current + gain @ (reference + rate * taus[j] - z)
        z = z + h * (phi1 @ np.array(rates(p, z, U)))
        if ramp is not None:
            z = z + ramp
        j += 1
    return j, z


def _stepper_inputs(seed):
    rng = np.random.default_rng(seed)
    z = rng.normal(size=8) * 0.1
    phi1 = np.eye(8) + 0.01 * rng.normal(size=(8, 8))
    return z, phi1, np.arange(5) * 2e-5, 2e-5, z.copy()


@pytest.mark.parametrize("law", ["zoh", "policy", "policy with a ramp"])
def test_the_substeps_step_the_state_in_place_until_it_drifts(law):
    p = Flex2Params(variant="physical", **ARM)
    z, phi1, taus, h, point = _stepper_inputs(3)
    current = np.array([2.0, -1.0])
    gain = reference = rate = ramp = None
    if law != "zoh":
        gain, reference, rate = np.linspace(-0.5, 1.0, 16).reshape(2, 8), z + 0.05, np.arange(1.0, 9.0)
    if law == "policy with a ramp":
        ramp = np.linspace(1e-6, 8e-6, 8)
    for tolerance in (1e9, 1e3):            # far: every sub-step; near: stops where z leaves the point
        expected_j, expected_z = substeps_by_hand(p, z, 0, taus, h, phi1, ramp, point, tolerance, current, gain,
                                                  reference, rate)
        work = z.copy()
        j = equations.substeps(equations.constants(p), work, 0, taus, h, phi1, ramp, point, tolerance, current,
                               gain, reference, rate)
        assert j == expected_j and np.array_equal(work, expected_z)
    assert 0 < expected_j < len(taus)        # the tight tolerance stopped it part-way


def test_the_substeps_resume_at_the_sub_step_they_are_given():
    p = Flex2Params(**ARM)
    z, phi1, taus, h, point = _stepper_inputs(4)
    work = z.copy()
    j = equations.substeps(equations.constants(p), work, 3, taus, h, phi1, None, point, 1e6, np.zeros(2),
                           None, None, None)
    expected_j, expected_z = substeps_by_hand(p, z, 3, taus, h, phi1, None, point, 1e6, np.zeros(2))
    assert j == expected_j == len(taus) and np.array_equal(work, expected_z)


def test_a_drift_of_exactly_the_tolerance_is_no_drift_and_a_nan_never_drifts():
    p = Flex2Params(**ARM)
    c, taus = equations.constants(p), np.zeros(1)
    point = np.zeros(8)
    edge = np.zeros(8)
    edge[2] = 0.5
    assert equations.substeps(c, edge.copy(), 0, taus, 0.0, np.eye(8), None, point, 0.5, np.zeros(2),
                              None, None, None) == 1
    beyond = edge.copy()
    beyond[2] = 0.5000001
    assert equations.substeps(c, beyond, 0, taus, 0.0, np.eye(8), None, point, 0.5, np.zeros(2),
                              None, None, None) == 0
    # A NaN anywhere before a drifted entry: no drift (its max would be NaN), the step goes on.
    nan = np.zeros(8)
    nan[0], nan[5] = math.nan, 10.0
    assert equations.substeps(c, nan, 0, taus, 0.0, np.eye(8), None, point, 0.5, np.zeros(2),
                              None, None, None) == 1
