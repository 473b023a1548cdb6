"""flex2 model: energy balance, equilibria, linearisation, the published variant's printed signs."""
import math

import numpy as np
import pytest

from arm_models.flex2 import model as fm


def energy(p, x):
    th, dth, thM, dthM = x[[0, 2]], x[[1, 3]], x[[4, 6]], x[[5, 7]]
    M = fm.mass_matrix(p, th[1])
    V = (p.m1 + p.m2) * p.g * p.L1 * math.cos(th[0]) + p.m2 * p.g * p.L2 * math.cos(th[0] + th[1])
    return 0.5 * dth @ M @ dth + V + 0.5 * p.J * dthM @ dthM + 0.5 * p.k_s * np.sum((thM - th) ** 2)


def power(p, x, U=np.zeros(2), h=1e-6):
    """dE/dt along the flow: a central difference of E along f (truncation ~1e6·h², round-off ~1e-12/h)."""
    f = fm.derivative(p, x, U)
    return (energy(p, x + h * f) - energy(p, x - h * f)) / (2 * h)


def test_physical_model_conserves_energy_without_friction_or_input():
    p = fm.Flex2Params(variant="physical", b_s=0.0, b_v=0.0, k_a=0.0)
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.normal(size=8)
        # The spring alone exchanges k_s·|θM − θ|·|θ̇| ~ 1e2–1e3 W: conservation must hold far below that.
        assert abs(power(p, x)) < 1e-3


def test_physical_model_dissipates_exactly_what_friction_takes():
    p = fm.Flex2Params(variant="physical")
    rng = np.random.default_rng(2)
    for _ in range(20):
        x = rng.normal(size=8)
        th_dot, m_dot = x[[1, 3]], x[[5, 7]]
        dissipated = (p.k_a * th_dot @ th_dot + p.b_v * m_dot @ m_dot
                      + p.b_s * np.sum((m_dot - th_dot) ** 2))
        assert power(p, x) == pytest.approx(-dissipated, rel=1e-5, abs=1e-3)


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_static_state_with_equilibrium_current_is_an_equilibrium(variant):
    p = fm.Flex2Params(variant=variant)
    th = np.array([math.pi / 3, math.pi / 2])
    thM = th + fm.gravity(p, *th) / p.k_s          # link balance: k_s(θM − θ) = G
    x = np.array([th[0], 0, th[1], 0, thM[0], 0, thM[1], 0])
    U = fm.equilibrium_current(p, x)
    assert np.allclose(fm.derivative(p, x, U), 0, atol=1e-9)


def test_published_motor_carries_the_printed_minus_ks_x1_load():
    """The published reading's check (docs/flex2-model.md): at the published steady state the motor holds k_s(x1 + x5), about 942 N·m."""
    p = fm.Flex2Params(variant="published")
    x = np.array([math.pi / 3 + 0.0202, 0, math.pi / 2 + 0.00544, 0, math.pi / 3 - 0.0186, 0, 0, 0])
    assert fm.equilibrium_current(p, x)[0] * p.k_t == pytest.approx(p.k_s * (x[0] + x[4]))
    assert p.k_s * (x[0] + x[4]) == pytest.approx(942, rel=0.01)


def test_published_P_has_the_printed_signs_and_physical_P_is_the_inverse():
    pub, phy = fm.Flex2Params(variant="published"), fm.Flex2Params(variant="physical")
    M = fm.mass_matrix(phy, 0.7)
    assert np.allclose(fm.link_inverse_inertia(phy, 0.7) @ M, np.eye(2))
    d = np.linalg.det(M)
    assert np.allclose(fm.link_inverse_inertia(pub, 0.7),
                       [[-M[1, 1] / d, -M[1, 0] / d], [-M[0, 1] / d, -M[0, 0] / d]])


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_linearisation_at_an_equilibrium_matches_the_analytic_one(variant):
    p = fm.Flex2Params(variant=variant)
    th = np.array([0.4, 1.1])
    thM = th + fm.gravity(p, *th) / p.k_s
    x = np.array([th[0], 0, th[1], 0, thM[0], 0, thM[1], 0])
    P = fm.link_inverse_inertia(p, th[1])
    c1, c12 = math.cos(th[0]), math.cos(th[0] + th[1])
    a = p.m2 * p.g * p.L2 * c12
    dG = np.array([[-(p.m1 + p.m2) * p.g * p.L1 * c1 - a, -a], [-a, -a]])
    A = np.zeros((8, 8))
    pos, vel, mpos, mvel = [0, 2], [1, 3], [4, 6], [5, 7]
    A[pos, vel] = 1
    A[mpos, mvel] = 1
    A[np.ix_(vel, pos)] = P @ (-p.k_s * np.eye(2) - dG)
    A[np.ix_(vel, vel)] = -(p.b_s + p.k_a) * P
    A[np.ix_(vel, mpos)] = p.k_s * P
    A[np.ix_(vel, mvel)] = p.b_s * P
    sign = -1.0 if variant == "published" else 1.0
    for i, (lp, lv, mp, mv) in enumerate(zip(pos, vel, mpos, mvel)):
        A[mv, lp] = sign * p.k_s / p.J
        A[mv, lv] = p.b_s / p.J
        A[mv, mp] = -p.k_s / p.J
        A[mv, mv] = -(p.b_s + p.b_v) / p.J
    J = fm.jacobian(p, x)
    assert np.allclose(J, A, rtol=1e-6, atol=1e-3)


def test_model_rejects_bad_parameters():
    with pytest.raises(ValueError, match="variant"):
        fm.Flex2Params(variant="nope")
    with pytest.raises(ValueError, match="J must be > 0"):
        fm.Flex2Params(J=0.0)
