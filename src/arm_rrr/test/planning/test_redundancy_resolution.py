"""arm_rrr.planning.redundancy_resolution: the resolved accelerations satisfy the task (J q̈ + J̇ q̇ = ẍ) and
minimise the torque norm of their case over the task's solutions; the square rates satisfy the full pose."""
import math

import numpy as np
import pytest

from arm_rrr.model import (RrrParams, forward_kinematics, full_jacobian, full_jacobian_dot, gravity,
                           inverse_dynamics, mass_matrix, task_jacobian, task_jacobian_dot)
from arm_rrr.planning.planner import simulate_local, simulate_square
from arm_rrr.planning.redundancy_resolution import (LOCAL_METHODS, SQUARE_METHODS, local_acceleration, matvec,
                                                   square_rates)
from arm_rrr.planning.square_task import orientation_profile, square_path
from arm_rrr.planning.table4_cases import case5_vertex_alphas

TEXTBOOK = RrrParams()


@pytest.mark.parametrize("method,weight", [("local_weighted", "inverse_inertia"), ("local_unweighted", "identity")])
def test_local_solution_minimises_its_torque_norm(method, weight):
    """With k = 1 the resolved q̈ minimises τᵀM⁻¹τ (case 1) resp. τᵀτ (case 2) over the constraint's solutions."""
    rng = np.random.default_rng(1)
    q = np.array([0.6, 1.3, -1.9])
    qd = rng.normal(size=3)
    xdd = rng.normal(size=2)
    qdd = local_acceleration(method, q, qd, xdd, 1.0, TEXTBOOK)
    null = np.linalg.svd(task_jacobian(q))[2][-1]  # J null = 0
    metric = np.linalg.inv(mass_matrix(q)) if weight == "inverse_inertia" else np.eye(3)

    def cost(acc):
        tau = inverse_dynamics(q, qd, acc)
        return tau @ metric @ tau

    base = cost(qdd)
    for step in (-1e-2, -1e-4, 1e-4, 1e-2):
        assert cost(qdd + step * null) > base




@pytest.mark.parametrize("method,weight", [("local_weighted", "inverse_inertia"), ("local_unweighted", "identity")])
def test_the_gravity_weight_k_leaves_1_minus_k_of_gravity_out_of_the_norm(method, weight):
    """With h = c + k g, M q̈ + h = τ − (1 − k) g: the resolution minimises the norm of τ − (1 − k) g."""
    rng = np.random.default_rng(2)
    q, qd, xdd = np.array([0.4, 1.1, -1.2]), rng.normal(size=3), rng.normal(size=2)
    k = 0.3
    qdd = local_acceleration(method, q, qd, xdd, k, TEXTBOOK)
    null = np.linalg.svd(task_jacobian(q))[2][-1]
    metric = np.linalg.inv(mass_matrix(q)) if weight == "inverse_inertia" else np.eye(3)

    def cost(acc):
        rest = inverse_dynamics(q, qd, acc) - (1 - k) * gravity(q)
        return rest @ metric @ rest
    for step in (-1e-3, 1e-3):
        assert cost(qdd + step * null) > cost(qdd)
    residual = task_jacobian(q) @ qdd + task_jacobian_dot(q, qd) @ qd - xdd
    np.testing.assert_allclose(residual, 0.0, atol=1e-10)


def test_the_gravity_weight_broadcasts_over_a_batch():
    q = np.array([[0.4, 1.1, -1.2], [0.6, 1.3, -1.9]])
    qd, xdd = np.zeros((2, 3)), np.array([[0.3, -0.1], [0.0, 0.2]])
    batch = local_acceleration("local_unweighted", q, qd, xdd, np.array([0.0, 0.9]), TEXTBOOK)
    for i, k in enumerate((0.0, 0.9)):
        np.testing.assert_allclose(batch[i], local_acceleration("local_unweighted", q[i], qd[i], xdd[i], k, TEXTBOOK),
                                   rtol=1e-12, atol=1e-14)


def test_an_unknown_local_method_is_refused():
    with pytest.raises(ValueError, match=r"^local method must be one of \('local_weighted', 'local_unweighted'\), "
                                         r"got 'nonredundant'$"):
        local_acceleration("nonredundant", np.zeros(3), np.zeros(3), np.zeros(2), 0.0)
    assert LOCAL_METHODS == ("local_weighted", "local_unweighted")
    assert SQUARE_METHODS == ("global_weighted", "global_unweighted", "nonredundant")


def test_matvec_multiplies_stacks():
    a = np.arange(12.0).reshape(2, 2, 3)
    v = np.array([[1.0, 0.0, -1.0], [2.0, 1.0, 0.0]])
    np.testing.assert_array_equal(matvec(a, v), [a[0] @ v[0], a[1] @ v[1]])


def test_square_rates_by_the_inverse_jacobian():
    q, x_dot, x_ddot = np.array([0.3, 1.2, -0.8]), np.array([0.2, -0.4, 0.5]), np.array([1.0, 0.3, -0.2])
    qd, qdd = square_rates(q, x_dot, x_ddot, TEXTBOOK)
    np.testing.assert_allclose(full_jacobian(q) @ qd, x_dot, atol=1e-12)
    np.testing.assert_allclose(full_jacobian(q) @ qdd + full_jacobian_dot(q, qd) @ qd, x_ddot, atol=1e-12)


def test_a_singular_pose_in_a_batch_gives_nan_there_and_the_rates_elsewhere():
    """θ2 = 0: the arm stretched, det J = l1 l2 sin θ2 = 0."""
    q = np.array([[0.3, 0.0, 0.0], [0.3, 1.2, -0.8]])
    x_dot, x_ddot = np.array([[0.2, -0.4, 0.5]] * 2), np.array([[1.0, 0.3, -0.2]] * 2)
    qd, qdd = square_rates(q, x_dot, x_ddot, TEXTBOOK)
    assert np.all(np.isnan(qd[0])) and np.all(np.isnan(qdd[0]))
    single = square_rates(q[1], x_dot[1], x_ddot[1], TEXTBOOK)
    np.testing.assert_allclose(qd[1], single[0], rtol=1e-12)
    np.testing.assert_allclose(qdd[1], single[1], rtol=1e-12)


@pytest.mark.parametrize("method", ["local_weighted", "local_unweighted"])
@pytest.mark.parametrize("k", [0.0, 0.7])
def test_local_solution_satisfies_the_task_constraint(method, k):
    """The stored samples satisfy J q̈ + J̇ q̇ = ẍ_ref to 1e-9 along the run (first 1.2 s: three sides)."""
    trajectory = simulate_local(method, k, math.radians(10.0), TEXTBOOK, duration=1.2)
    _, _, xdd = square_path(trajectory.t)
    q, qd, qdd = trajectory.q, trajectory.qd, trajectory.qdd
    residual = (task_jacobian(q) @ qdd[..., None])[..., 0] + (task_jacobian_dot(q, qd) @ qd[..., None])[..., 0]
    assert np.max(np.abs(residual - xdd)) < 1e-9


def test_square_solution_satisfies_the_full_constraint():
    alphas = case5_vertex_alphas(math.radians(15.0))
    trajectory = simulate_square(alphas, TEXTBOOK)
    _, xd, xdd = square_path(trajectory.t)
    _, ad, add = orientation_profile(alphas, trajectory.t)
    q, qd, qdd = trajectory.q, trajectory.qd, trajectory.qdd
    jac = full_jacobian(q)
    assert np.max(np.abs((jac @ qd[..., None])[..., 0] - np.column_stack([xd, ad]))) < 1e-9
    acc = (jac @ qdd[..., None])[..., 0] + (full_jacobian_dot(q, qd) @ qd[..., None])[..., 0]
    assert np.max(np.abs(acc - np.column_stack([xdd, add]))) < 1e-9
    # Open-loop Euler integration of q̇ = J⁻¹ẋ drifts O(dt) from the prescribed path: ~1.7 mm after 2 s.
    x_ref, _, _ = square_path(trajectory.t)
    assert np.max(np.abs(forward_kinematics(q)[:, :2] - x_ref)) < 5e-3
