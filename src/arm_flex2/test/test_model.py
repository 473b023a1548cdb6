"""flex2 model: Table 2's arm, energy balance, equilibria, linearisation, the published variant's printed signs."""
import math

import numpy as np
import pytest

from arm_flex2 import model as fm
from arm_flex2.parameters import FLEX2_MODEL_PARAMETERS


def energy(p, x):
    th, dth, thM, dthM = x[[0, 2]], x[[1, 3]], x[[4, 6]], x[[5, 7]]
    M = fm.mass_matrix(p, th[1])
    V = (p.m1 + p.m2) * p.g * p.L1 * math.cos(th[0]) + p.m2 * p.g * p.L2 * math.cos(th[0] + th[1])
    return 0.5 * dth @ M @ dth + V + 0.5 * p.J * dthM @ dthM + 0.5 * p.k_s * np.sum((thM - th) ** 2)


def power(p, x, U=np.zeros(2), h=1e-6):
    """dE/dt along the flow: a central difference of E along f (truncation ~1e6·h², round-off ~1e-12/h)."""
    f = fm.derivative(p, x, U)
    return (energy(p, x + h * f) - energy(p, x - h * f)) / (2 * h)


# Table 2's unit masses cannot tell m2·x from x/m2: the energy balance is also checked on this arm.
OTHER = dict(m1=1.5, m2=0.7, L1=0.9, L2=0.6)
ARMS = pytest.mark.parametrize("arm", [{}, OTHER], ids=["table2", "other"])


@ARMS
def test_physical_model_conserves_energy_without_friction_or_input(arm):
    p = fm.Flex2Params(variant="physical", b_s=0.0, b_v=0.0, k_a=0.0, **arm)
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.normal(size=8)
        # The spring alone exchanges k_s·|θM − θ|·|θ̇| ~ 1e2–1e3 W: conservation must hold far below that.
        assert abs(power(p, x)) < 1e-3


@ARMS
def test_physical_model_dissipates_exactly_what_friction_takes(arm):
    p = fm.Flex2Params(variant="physical", **arm)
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
    with pytest.raises(ValueError, match=r"^variant must be one of \('published', 'physical'\), got 'nope'$"):
        fm.Flex2Params(variant="nope")


@pytest.mark.parametrize("name", ["m1", "m2", "L1", "L2", "k_t", "J"])
def test_model_rejects_a_zero_mass_length_torque_constant_or_inertia_naming_it(name):
    with pytest.raises(ValueError, match=rf"^{name} must be > 0, got 0\.0$"):
        fm.Flex2Params(**{name: 0.0})


def test_model_defaults_are_the_nodes_defaults():
    """`Flex2Params()` (the twins, the offline studies) is the arm the nodes build from their schema's defaults."""
    schema = {p.name: p.default for p in FLEX2_MODEL_PARAMETERS}
    assert fm.Flex2Params() == fm.Flex2Params.from_config({**schema, "Ts": 1e-3, "gains": "published"})
    assert fm.Flex2Params.from_config({"k_s": 480.0}) == fm.Flex2Params().with_(k_s=480.0)
    assert next(p.choices for p in FLEX2_MODEL_PARAMETERS if p.name == "variant") == fm.VARIANTS


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_the_currents_act_on_the_motor_accelerations_only_through_B(variant):
    """f is affine in U with the input matrix B: f(x, U) − f(x, 0) = B U, B[5, 0] = B[7, 1] = k_t / J."""
    p = fm.Flex2Params(variant=variant)
    B = fm.input_matrix(p)
    expected = np.zeros((8, 2))
    expected[5, 0] = expected[7, 1] = p.k_t / p.J
    assert np.array_equal(B, expected)
    x, U = np.random.default_rng(3).normal(size=8), np.array([2.5, -1.5])
    assert np.allclose(fm.derivative(p, x, U) - fm.derivative(p, x, np.zeros(2)), B @ U, rtol=1e-9, atol=1e-6)


def test_joint_names_follow_the_state_order_of_the_recordings():
    # x = (θ1, θ̇1, θ2, θ̇2, θM1, θ̇M1, θM2, θ̇M2): position = x[0::2], velocity = x[1::2], in the README's order.
    assert fm.JOINT_NAMES == ("link1", "link2", "motor1", "motor2")
    assert fm.MOTOR_NAMES == fm.JOINT_NAMES[2:]


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_jacobian_is_its_documented_central_difference(variant):
    """Column j = (f(x + δ_j e_j) − f(x − δ_j e_j)) / (2 δ_j), δ_j = eps·max(1, |x_j|), at U = 0."""
    p = fm.Flex2Params(variant=variant)
    x = np.array([0.4, -3.0, 1.1, 0.5, 0.45, 20.0, 1.2, -0.2])
    for eps, jacobian in ((1e-7, fm.jacobian(p, x)), (1e-5, fm.jacobian(p, x, eps=1e-5))):   # the default, another
        columns = []
        for j in range(8):
            step = np.zeros(8)
            step[j] = eps * max(1.0, abs(x[j]))
            columns.append((fm.derivative(p, x + step, np.zeros(2)) - fm.derivative(p, x - step, np.zeros(2)))
                           / (2 * step[j]))
        assert np.array_equal(jacobian, np.column_stack(columns))


# Table 2 of the source (SI units): the arm every run, twin and study starts from.
TABLE2 = dict(m1=1.0, m2=1.0, L1=0.8, L2=0.8, g=9.8, k_t=0.8, k_s=450.0, b_s=510.0, k_a=6.0, b_v=0.02, J=0.0002)


def test_the_default_model_is_table2s_arm_in_the_published_variant():
    p = fm.Flex2Params()
    assert {name: getattr(p, name) for name in TABLE2} == TABLE2 and p.variant == "published"


def test_a_model_from_a_configuration_takes_its_parameters_and_ignores_the_rest():
    p = fm.Flex2Params.from_config({"m2": 0.1, "L2": 0.05, "variant": "physical", "Ts": 1e-3, "gains": "lqr"})
    assert p == fm.Flex2Params(m2=0.1, L2=0.05, variant="physical")
    assert p.with_(k_s=480.0) == fm.Flex2Params(m2=0.1, L2=0.05, variant="physical", k_s=480.0)
    assert p.with_(k_s=480.0) is not p and p.k_s == 450.0          # immutable: a changed copy


def test_the_mass_matrix_is_eq_2_43():
    p = fm.Flex2Params(**OTHER)
    for th2 in (0.0, 0.7, -2.4):
        c2 = math.cos(th2)
        m11 = (p.m1 + p.m2) * p.L1 ** 2 + p.m2 * p.L2 ** 2 + 2 * p.m2 * p.L1 * p.L2 * c2
        m12 = p.m2 * p.L2 ** 2 + p.m2 * p.L1 * p.L2 * c2
        assert np.allclose(fm.mass_matrix(p, th2), [[m11, m12], [m12, p.m2 * p.L2 ** 2]], rtol=1e-14)


def test_gravity_is_the_gradient_of_eq_2_40s_potential():
    p, h = fm.Flex2Params(**OTHER), 1e-6

    def V(th1, th2):
        return p.m1 * p.g * p.L1 * math.cos(th1) + p.m2 * p.g * (p.L1 * math.cos(th1) + p.L2 * math.cos(th1 + th2))
    for th1, th2 in ((0.4, 1.1), (-2.0, 0.3)):
        numeric = [(V(th1 + h, th2) - V(th1 - h, th2)) / (2 * h), (V(th1, th2 + h) - V(th1, th2 - h)) / (2 * h)]
        assert np.allclose(fm.gravity(p, th1, th2), numeric, rtol=1e-7)


def test_the_physical_equilibrium_current_holds_the_motor_spring():
    """k_t U = k_s (θM − θ) at rest (physical); the printed row makes it k_s (θM + θ)."""
    p = fm.Flex2Params(variant="physical", **OTHER)
    x = np.array([0.3, 0, 1.2, 0, 0.5, 0, 0.9, 0])
    assert np.allclose(fm.equilibrium_current(p, x) * p.k_t, p.k_s * (x[[4, 6]] - x[[0, 2]]), rtol=1e-14)
    published = p.with_(variant="published")
    assert np.allclose(fm.equilibrium_current(published, x) * p.k_t, p.k_s * (x[[4, 6]] + x[[0, 2]]), rtol=1e-14)


def column_jacobian(p, x, eps=1e-7):
    """∂f/∂x by central differences, one column at a time, as the model's docstring defines it."""
    A = np.empty((8, 8))
    for j in range(8):
        dx = np.zeros(8)
        dx[j] = eps * max(1.0, abs(x[j]))
        A[:, j] = (fm.derivative(p, x + dx, np.zeros(2)) - fm.derivative(p, x - dx, np.zeros(2))) / (2 * dx[j])
    return A


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_the_jacobian_equals_its_column_by_column_definition_bit_for_bit(variant):
    p = fm.Flex2Params(variant=variant, m2=0.1, L2=0.05)
    rng = np.random.default_rng(13)
    for _ in range(20):
        x = rng.normal(size=8) * np.array([2, 20, 2, 20, 2, 50, 2, 50])
        assert np.array_equal(fm.jacobian(p, x), column_jacobian(p, x))


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_the_derivative_of_a_model_is_one_function_per_model(variant):
    p = fm.Flex2Params(variant=variant)
    assert fm.derivative_function(p) is fm.derivative_function(fm.Flex2Params(variant=variant))
    other = fm.derivative_function(p.with_(k_s=480.0))
    x, U = np.random.default_rng(13).normal(size=8), np.array([3.0, -2.0])
    assert not np.array_equal(other(x, U), fm.derivative(p, x, U))   # a changed model is not served from cache
