"""arm_rpp.model: the decoupled joint models (eqs 20-22 and section 3.2 as printed), their exact zero-order-hold
step, and the forward kinematics of DH table 1."""
import math

import numpy as np
import pytest

from arm_rpp.lqr import PUBLISHED_GAINS
from arm_rpp.model import (
    JOINT_NAMES, MODELS, TRANSFER_FUNCTIONS, RppParams, RppPlant, dh_table, dh_transform, forward_kinematics,
    joint_matrices, printed_forward_kinematics, transfer_function_matrices, zoh_discretization)

TEST_POINTS = np.array([0.3 + 0.7j, -1.1 + 2.0j, 2.5 - 0.4j, 0.05j + 4.0])


def frequency_response(a, b, s):
    """First state's response e1ᵀ (sI − A)⁻¹ B at complex s."""
    return np.linalg.solve(s * np.eye(a.shape[0]) - a, b)[0]



# --- joint models ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_transfer_function_model_realises_eqs_20_to_22(joint):
    a, b = joint_matrices("transfer_function", joint)
    num, den = TRANSFER_FUNCTIONS[joint]
    for s in TEST_POINTS:
        assert frequency_response(a, b, s) == pytest.approx(np.polyval(num, s) / np.polyval(den, s), rel=1e-12)


def test_printed_state_space_is_not_a_realisation_of_the_transfer_functions():
    printed = {  # the transfer functions u → x[0] stated in arm_rpp.model's docstring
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
    from scipy.integrate import solve_ivp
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




def test_the_models_as_the_source_prints_them():
    """Eqs 20-22 and section 3.2 (docs/rpp.md); DH table 1's d1 = 0.245 m and a2 = 0.11 m."""
    assert TRANSFER_FUNCTIONS == {"joint1": ((20.0,), (20.0, -2.5, 1.0)), "joint2": ((2.0,), (2.0, 0.0, 1.0)),
                                  "joint3": ((5.0,), (10.0, 0.0, 1.0))}
    a1, b1 = joint_matrices("printed_state_space", "joint1")
    np.testing.assert_array_equal(a1, [[0, 1, 0, 0], [0, -100, 0.3, 0], [0, 0, 0, 1], [0, 0, 1.667, 0]])
    np.testing.assert_array_equal(b1, [0.0, -0.1, 0.0, -2.5])
    a2, b2 = joint_matrices("printed_state_space", "joint2")
    np.testing.assert_array_equal(a2, [[0, 1], [0, 0]])
    np.testing.assert_array_equal(b2, [0.0, -24.513])
    a3, b3 = joint_matrices("printed_state_space", "joint3")
    np.testing.assert_array_equal(a3, [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0.2, 0, 0, 0]])
    np.testing.assert_array_equal(b3, [0.0, -2.5, 0.0, 1.0])
    assert (RppParams().model, RppParams().d1, RppParams().a2) == ("transfer_function", 0.245, 0.11)
    assert JOINT_NAMES == ("joint1", "joint2", "joint3") and MODELS == ("transfer_function", "printed_state_space")


def test_a_second_order_transfer_function_as_position_and_velocity():
    """b/(a2 s² + a1 s + a0): q̈ = (b u − a1 q̇ − a0 q)/a2."""
    a, b = transfer_function_matrices((6.0,), (2.0, 3.0, 4.0))
    np.testing.assert_array_equal(a, [[0.0, 1.0], [-2.0, -1.5]])
    np.testing.assert_array_equal(b, [0.0, 3.0])
    for num, den in (((1.0, 2.0), (1.0, 0.0, 1.0)), ((1.0,), (1.0, 1.0)), ((1.0,), (0.0, 1.0, 1.0))):
        with pytest.raises(ValueError, match=r"^expected b/\(a2 s² \+ a1 s \+ a0\), got num="):
            transfer_function_matrices(num, den)


def test_an_unknown_joint_or_model_is_refused():
    with pytest.raises(ValueError, match=r"^joint must be one of \('joint1', 'joint2', 'joint3'\), got 'joint4'$"):
        joint_matrices("transfer_function", "joint4")
    with pytest.raises(ValueError, match=r"^model must be one of \('transfer_function', 'printed_state_space'\), "
                                         r"got 'coupled'$"):
        joint_matrices("coupled", "joint1")
    with pytest.raises(ValueError, match=r"^model must be one of .*, got 'coupled'$"):
        RppParams(model="coupled")


def test_the_zero_order_hold_of_a_double_integrator_by_hand():
    """Printed joint 2, ẋ = (x2, −24.513 u): Φ = [[1, dt], [0, 1]], Γ = −24.513 (dt²/2, dt)."""
    phi, gamma = zoh_discretization("printed_state_space", "joint2", 0.1)
    np.testing.assert_allclose(phi, [[1.0, 0.1], [0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(gamma, [-24.513 * 0.005, -24.513 * 0.1], rtol=1e-12)
    for dt in (0.0, -1e-3):
        with pytest.raises(ValueError, match=rf"^dt must be > 0, got {dt!r}$"):
            zoh_discretization("transfer_function", "joint1", dt)


def test_the_plant_lays_the_joints_side_by_side():
    plant = RppPlant(RppParams(model="printed_state_space"))
    assert [plant.joint_slice(j) for j in range(3)] == [slice(0, 4), slice(4, 6), slice(6, 10)]
    assert RppPlant().n_states == 6 and RppPlant().params == RppParams()
    x = np.arange(10.0)
    u = np.array([1.0, 2.0, 3.0])
    dx = plant.derivative(x, u)
    for j, name in enumerate(JOINT_NAMES):
        a, b = joint_matrices("printed_state_space", name)
        np.testing.assert_allclose(dx[plant.joint_slice(j)], a @ x[plant.joint_slice(j)] + b * u[j])
    with pytest.raises(ValueError, match=r"^u must have 3 entries, got shape \(2,\)$"):
        plant.derivative(x, [1.0, 2.0])


def test_the_standard_dh_transform_by_hand():
    """Rz(θ) Tz(d) Tx(a) Rx(α) with θ = 90°, d = 0.5, a = 2, α = 90°."""
    np.testing.assert_allclose(dh_transform(2.0, math.pi / 2, 0.5, math.pi / 2),
                               [[0, 0, 1, 0], [1, 0, 0, 2], [0, 1, 0, 0.5], [0, 0, 0, 1]], atol=1e-15)


def test_dh_table_1():
    assert dh_table((0.3, 0.2, 0.1)) == ((0.0, 0.0, 0.245, 0.3), (0.11, -math.pi / 2, 0.2, 0.0),
                                         (0.0, 0.0, 0.1, 0.0))
    other = RppParams(d1=0.5, a2=0.2)
    assert dh_table((0.3, 0.2, 0.1), other)[0][2] == 0.5 and dh_table((0.3, 0.2, 0.1), other)[1][0] == 0.2
    assert forward_kinematics((0.0, 0.2, 0.1), other) == pytest.approx([0.2, 0.1, 0.7])


def test_the_printed_eq_1_by_hand():
    assert printed_forward_kinematics((math.pi / 2, 0.1, 0.15)) == pytest.approx([-0.5, 0.0, 0.345], abs=1e-15)
