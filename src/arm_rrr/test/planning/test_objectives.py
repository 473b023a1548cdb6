"""arm_rrr.planning.objectives: the batched costs equal single runs, and an infeasible input costs a penalty
graded by how far outside the reachable set it is."""
import math

import numpy as np
import pytest

from arm_rrr.model import RrrParams
from arm_rrr.planning.objectives import (BLOWUP_COST, INFEASIBLE_COST, angle_outside, local_objective,
                                         path_wrist_violation, square_objective)
from arm_rrr.planning.planner import simulate_local, simulate_square
from arm_rrr.planning.square_task import time_grid
from arm_rrr.planning.table4_cases import case5_vertex_alphas
from arm_rrr.planning.torque_metrics import weighted_torque_metric

TEXTBOOK = RrrParams()
PUBLISHED = RrrParams(mass_matrix="published")


def test_infeasible_initial_orientation_gets_a_graded_penalty():
    alphas = np.radians([0.0, -25.0, -30.0, -60.0, 170.0, 150.0])
    cost = local_objective("local_weighted", np.zeros(alphas.size), alphas, PUBLISHED, duration=0.05)
    assert cost[0] < 100.0
    assert np.all(cost[1:] > INFEASIBLE_COST)
    assert cost[1] < cost[2] < cost[3]  # further below −24.295° costs more
    assert cost[5] < cost[4]  # 150° is nearer the upper bound 114.295° than 170°
    assert cost[2] == pytest.approx(INFEASIBLE_COST * (1 + math.radians(30.0 - 24.29519)), rel=1e-4)


def test_the_penalties_sit_far_above_any_feasible_cost():
    assert (INFEASIBLE_COST, BLOWUP_COST) == (1e4, 1e5)     # feasible E is ~40-70 N m


def test_the_angular_distance_to_an_interval_on_the_circle():
    lo, hi = -0.5, 1.0
    np.testing.assert_allclose(angle_outside([0.0, -0.5, 1.0, 1.2, -0.7, 1.0 + 2 * math.pi, math.pi], lo, hi),
                               [0.0, 0.0, 0.0, 0.2, 0.2, 0.0, math.pi - 0.25 - 0.75], atol=1e-12)


def test_the_wrist_overshoot_of_a_pose_by_hand():
    """At t = 1 s the hand is on vertex 3 (2, 2) at α_3: with α_3 = 0 the wrist is at (1, 2), √5 m from the base,
    √5 − 2 beyond the reach l1 + l2; with α_3 = 45° it is at (2 − √½, 2 − √½), within it."""
    alphas = case5_vertex_alphas(0.0)
    alphas[2] = 0.0
    assert path_wrist_violation(alphas[None, :], TEXTBOOK, np.array([1.0])) == pytest.approx([math.sqrt(5) - 2])
    alphas[2] = math.radians(45.0)
    assert path_wrist_violation(alphas[None, :], TEXTBOOK, np.array([1.0])) == [0.0]
    folded = RrrParams(lengths=(2.0, 0.5, 1.0))       # the wrist must stay 1.5 m from the base at least
    alphas[0] = math.radians(-135.0)                    # wrist at (1.5 + √½, 1.5 + √½) from vertex 1 at t = 0
    far = math.hypot(1.5 + math.sqrt(0.5), 1.5 + math.sqrt(0.5))
    assert path_wrist_violation(alphas[None, :], folded, np.array([0.0])) == pytest.approx([far - 2.5])


def test_an_infeasible_path_costs_its_overshoot_over_l3():
    alphas = case5_vertex_alphas(0.0)
    alphas[2] = 0.0
    t = time_grid(1e-3, 2.0)
    overshoot = path_wrist_violation(alphas[None, :], TEXTBOOK, t)[0]
    cost = square_objective("global_unweighted", alphas, TEXTBOOK)
    assert cost == pytest.approx([INFEASIBLE_COST * (1 + overshoot / 1.0)], rel=1e-12)
    short_hand = RrrParams(lengths=(1.2, 1.2, 0.5))
    overshoot = path_wrist_violation(alphas[None, :], short_hand, t)[0]
    assert overshoot > 0 and square_objective("global_unweighted", alphas, short_hand) == \
        pytest.approx([INFEASIBLE_COST * (1 + overshoot / 0.5)], rel=1e-12)


def test_a_rollout_that_blows_up_costs_the_blow_up_cost():
    """An arm just long enough to reach vertex 1 stretched out (α_1A = 45°): the task Jacobian is singular there.
    For the square cases, a hand l3 = |p_1| held at 45°: the wrist starts on the base, the elbow folded (θ2 = π)."""
    stretched = RrrParams(lengths=(1.0, 0.5, 1.5 * math.sqrt(2) - 1.5))
    with np.errstate(over="ignore"):
        cost = local_objective("local_weighted", [0.0, 0.0], [math.radians(45.0), 0.0], stretched, duration=0.05)
    assert cost[0] == BLOWUP_COST and cost[1] > INFEASIBLE_COST      # the second cannot start: α_1A ≠ 45°
    folded = RrrParams(lengths=(1.0, 1.0, 1.5 * math.sqrt(2)))
    alphas = np.full(5, math.radians(45.0))
    assert path_wrist_violation(alphas[None, :], folded, time_grid(1e-3, 0.2)) == [0.0]     # a feasible path
    for method in ("global_weighted", "global_unweighted"):
        assert square_objective(method, alphas, folded, duration=0.2) == [BLOWUP_COST]


def test_batched_objective_equals_single_runs():
    k = np.array([0.0, 0.5])
    alpha = np.radians([0.0, 20.0])
    batch = local_objective("local_unweighted", k, alpha, TEXTBOOK, duration=0.3)
    singles = [simulate_local("local_unweighted", ki, ai, TEXTBOOK, duration=0.3).E for ki, ai in zip(k, alpha)]
    assert np.allclose(batch, singles, rtol=1e-12)


def test_the_local_cost_follows_its_grid_and_arm():
    base = local_objective("local_weighted", 0.0, 0.0, TEXTBOOK, duration=0.3)
    assert base == pytest.approx([simulate_local("local_weighted", 0.0, 0.0, TEXTBOOK, duration=0.3).E], rel=1e-12)
    assert local_objective("local_weighted", 0.0, 0.0, TEXTBOOK, dt=2e-3, duration=0.3) != pytest.approx(base)
    assert local_objective("local_weighted", 0.0, 0.0, PUBLISHED, duration=0.3) != pytest.approx(base)


def test_the_weighted_and_the_plain_square_costs_are_their_metrics_of_the_rollout():
    alphas = case5_vertex_alphas(math.radians(15.0))
    tr = simulate_square(alphas, TEXTBOOK, duration=0.3)
    weighted = square_objective("global_weighted", alphas[None, :], TEXTBOOK, duration=0.3)
    plain = square_objective("global_unweighted", alphas[None, :], TEXTBOOK, duration=0.3)
    assert weighted == pytest.approx([weighted_torque_metric(tr.q, tr.tau, TEXTBOOK)], rel=1e-12)
    assert plain == pytest.approx([tr.E], rel=1e-12)
    assert square_objective("nonredundant", alphas, TEXTBOOK, duration=0.3) == pytest.approx(plain, rel=1e-12)
    assert square_objective("global_unweighted", alphas, TEXTBOOK, dt=2e-3, duration=0.3) != pytest.approx(plain)


def test_infeasible_orientation_path_gets_a_graded_penalty():
    good = case5_vertex_alphas(0.0)
    bad, worse = good.copy(), good.copy()
    bad[2], worse[2] = math.radians(0.0), math.radians(-20.0)  # vertex 3 needs α in about [17°, 73°]
    cost = square_objective("global_unweighted", np.array([good, bad, worse]), PUBLISHED, duration=2.0)
    assert cost[0] < 100.0 and INFEASIBLE_COST < cost[1] < cost[2]
