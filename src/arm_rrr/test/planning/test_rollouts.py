"""arm_rrr.planning.rollouts: the batched integration along the square against a second, plain implementation of
the source's loop (semi-implicit Euler for the local cases, explicit Euler for the square ones), the published
rows of Table 4, and batches against single rollouts."""
import math
import warnings

import numpy as np
import pytest

from arm_rrr.model import RrrParams, inverse_dynamics, inverse_kinematics, orientation_range
from arm_rrr.planning.redundancy_resolution import local_acceleration, square_rates
from arm_rrr.planning.rollouts import rollout_local, rollout_square
from arm_rrr.planning.square_task import orientation_profile, square_path, time_grid
from arm_rrr.planning.table4_cases import case5_vertex_alphas
from arm_rrr.planning.torque_metrics import torque_metrics

TEXTBOOK = RrrParams()
PUBLISHED = RrrParams(mass_matrix="published")
# Table 4's visible rows as printed (E, max|τ1|, max|τ2|, max|τ3| [N m]), written here from the source.
PAPER = {"1a": (51.03, 82.63, 32.31, 8.77), "5a": (66.65, 178.82, 28.20, 8.26)}


def plain_local(method, k, alpha, params, t):
    """The printed loop, one sample at a time: q̇ += dt q̈, then q += dt q̇ (the updated velocity)."""
    q, qd, dt = inverse_kinematics(1.5, 1.5, alpha, params), np.zeros(3), t[1] - t[0]
    rows = []
    for xdd in square_path(t)[2]:
        qdd = local_acceleration(method, q, qd, xdd, k, params)
        rows.append((q, qd, qdd, inverse_dynamics(q, qd, qdd, params)))
        qd = qd + dt * qdd
        q = q + dt * qd
    return [np.array(series) for series in zip(*rows)]


def plain_square(alphas, params, t):
    """q += dt q̇ with q̇ = J⁻¹ ẋ of the current pose (explicit Euler)."""
    q, dt = inverse_kinematics(1.5, 1.5, alphas[0], params), t[1] - t[0]
    _, xd, xdd = square_path(t)
    _, ad, add = orientation_profile(alphas, t)
    rows = []
    for n in range(len(t)):
        qd, qdd = square_rates(q, np.append(xd[n], ad[n]), np.append(xdd[n], add[n]), params)
        rows.append((q, qd, qdd, inverse_dynamics(q, qd, qdd, params)))
        q = q + dt * qd
    return [np.array(series) for series in zip(*rows)]


@pytest.mark.parametrize("method", ["local_weighted", "local_unweighted"])
def test_local_rollout_is_the_printed_loop(method):
    t = time_grid(1e-3, 0.2)
    out = rollout_local(method, [0.6], inverse_kinematics(1.5, 1.5, 0.2)[None, :], TEXTBOOK, t)
    for got, expected in zip(out, plain_local(method, 0.6, 0.2, TEXTBOOK, t)):
        assert got.shape == (1, 201, 3)
        np.testing.assert_allclose(got[0], expected, rtol=1e-10, atol=1e-10)


def test_square_rollout_is_explicit_euler_on_the_inverse_jacobian():
    t = time_grid(1e-3, 0.2)
    alphas = case5_vertex_alphas(math.radians(15.0))
    out = rollout_square(alphas[None, :], TEXTBOOK, t)
    for got, expected in zip(out, plain_square(alphas, TEXTBOOK, t)):
        np.testing.assert_allclose(got[0], expected, rtol=1e-10, atol=1e-10)


def test_a_coarser_grid_integrates_with_its_own_step():
    t = time_grid(4e-3, 0.2)
    out = rollout_local("local_weighted", [0.0], inverse_kinematics(1.5, 1.5, 0.0)[None, :], TEXTBOOK, t)
    np.testing.assert_allclose(out.q[0], plain_local("local_weighted", 0.0, 0.0, TEXTBOOK, t)[0], rtol=1e-10)


def test_a_batch_is_its_rollouts_side_by_side():
    t = time_grid(1e-3, 0.1)
    k, alphas = np.array([0.0, 0.8]), np.radians([0.0, 30.0])
    q0 = inverse_kinematics(1.5, 1.5, alphas)
    batch = rollout_local("local_unweighted", k, q0, TEXTBOOK, t)
    for i in range(2):
        single = rollout_local("local_unweighted", k[i:i + 1], q0[i:i + 1], TEXTBOOK, t)
        for got, expected in zip(batch, single):
            np.testing.assert_allclose(got[i], expected[0], rtol=1e-12, atol=1e-12)
    vertex = np.array([case5_vertex_alphas(0.0), case5_vertex_alphas(math.radians(20.0))])
    square = rollout_square(vertex, TEXTBOOK, t)
    for i in range(2):
        np.testing.assert_allclose(square.tau[i], rollout_square(vertex[i:i + 1], TEXTBOOK, t).tau[0], rtol=1e-12)


def test_a_rollout_through_a_singular_pose_gives_non_finite_samples_silently():
    """Started with the arm stretched (θ2 = 0 at the upper end of the reachable α_1A), J is singular."""
    _, hi = orientation_range(1.5, 1.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = rollout_square(case5_vertex_alphas(hi)[None, :], TEXTBOOK, time_grid(1e-3, 0.2))
    assert not np.all(np.isfinite(out.tau))


def test_rollouts_reproduce_the_visible_rows_of_table_4_with_the_appendix_inertia():
    t = time_grid()
    local = rollout_local("local_weighted", [0.0], inverse_kinematics(1.5, 1.5, 0.0, PUBLISHED)[None, :],
                          PUBLISHED, t)
    square = rollout_square(case5_vertex_alphas(0.0)[None, :], PUBLISHED, t)
    for row, rollout in (("1a", local), ("5a", square)):
        E, tau_max = torque_metrics(rollout.tau[0])
        assert np.allclose([E, *tau_max], PAPER[row], rtol=5e-3, atol=0.0), (row, E, tau_max)
