"""What the rrr optimiser minimises: the cost of batches of candidate inputs, penalised where infeasible.

- Local cases (1, 2): E (eqs 52, 53) of the local rollout for each (k, α_1A).
- Global cases (3, 4): over the five vertex orientations, case 3 the weighted mean E_M = mean √(τᵀM⁻¹τ), case 4 E.

An unreachable start or a pose path that leaves the workspace is not an error here: it costs
INFEASIBLE_COST · (1 + distance), graded by how far outside the reachable set it is, so the search is pushed back;
a rollout that blows up (a singular Jacobian) costs BLOWUP_COST.
"""
from __future__ import annotations

import numpy as np

from arm_rrr.model import DEFAULT_PARAMS, RrrParams, inverse_kinematics, orientation_range
from arm_rrr.planning.rollouts import rollout_local, rollout_square
from arm_rrr.planning.square_task import DT, PATH_DURATION, SQUARE_VERTICES, orientation_profile, square_path, time_grid
from arm_rrr.planning.torque_metrics import torque_metrics, weighted_torque_metric

INFEASIBLE_COST = 1.0e4  # [N m], far above any feasible E (~40-70 N m)
BLOWUP_COST = 1.0e5  # [N m], a rollout that produced non-finite torques


def angle_outside(alpha, lo: float, hi: float):
    """Angular distance [rad] of α from the interval [lo, hi] on the circle (0 inside)."""
    alpha = np.asarray(alpha, dtype=float)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    offset = np.abs(np.arctan2(np.sin(alpha - centre), np.cos(alpha - centre)))
    return np.maximum(offset - half, 0.0)


def path_wrist_violation(vertex_alphas, params: RrrParams, t):
    """Largest overshoot [m] of the wrist's distance from the base outside [|l1−l2|, l1+l2] along the pose path
    of each vertex-orientation row (S, 5) → (S,)."""
    x_ref, _, _ = square_path(t)
    alpha, _, _ = orientation_profile(vertex_alphas, t)
    l3 = params.lengths[2]
    wrist = np.hypot(x_ref[:, 0] - l3 * np.cos(alpha), x_ref[:, 1] - l3 * np.sin(alpha))
    r_min, r_max = params.wrist_range
    return np.max(np.maximum(wrist - r_max, r_min - wrist).clip(min=0.0), axis=-1)


def local_objective(method: str, k, alpha_1a, params: RrrParams = DEFAULT_PARAMS, *, dt: float = DT,
                    duration: float = PATH_DURATION) -> np.ndarray:
    """E [N m] of local rollouts for k (S,), α_1A (S,) [rad]; an unreachable α_1A costs
    INFEASIBLE_COST · (1 + angular distance [rad] to the reachable interval)."""
    k, alpha_1a = np.broadcast_arrays(np.atleast_1d(np.asarray(k, dtype=float)),
                                      np.atleast_1d(np.asarray(alpha_1a, dtype=float)))
    x1, y1 = SQUARE_VERTICES[0]
    lo, hi = orientation_range(x1, y1, params)
    outside = angle_outside(alpha_1a, lo, hi)
    cost = INFEASIBLE_COST * (1.0 + outside)
    feasible = outside == 0.0
    if np.any(feasible):
        q0 = inverse_kinematics(x1, y1, alpha_1a[feasible], params)
        rollout = rollout_local(method, k[feasible], q0, params, time_grid(dt, duration))
        energy = torque_metrics(rollout.tau)[0]
        cost[feasible] = np.where(np.isfinite(energy), energy, BLOWUP_COST)
    return cost


def square_objective(method: str, vertex_alphas, params: RrrParams = DEFAULT_PARAMS, *, dt: float = DT,
                     duration: float = PATH_DURATION) -> np.ndarray:
    """Cost [N m] of prescribed-orientation rollouts for vertex orientations (S, 5) [rad]: E_M for
    ``global_weighted`` (case 3), E otherwise (case 4, and case 5's E); a pose path that leaves the workspace
    costs INFEASIBLE_COST · (1 + overshoot / l3)."""
    vertex_alphas = np.atleast_2d(np.asarray(vertex_alphas, dtype=float))
    t = time_grid(dt, duration)
    overshoot = path_wrist_violation(vertex_alphas, params, t)
    cost = INFEASIBLE_COST * (1.0 + overshoot / params.lengths[2])
    feasible = overshoot == 0.0
    if np.any(feasible):
        rollout = rollout_square(vertex_alphas[feasible], params, t)
        if method == "global_weighted":
            value = weighted_torque_metric(rollout.q, rollout.tau, params)
        else:
            value = torque_metrics(rollout.tau)[0]
        cost[feasible] = np.where(np.isfinite(value), value, BLOWUP_COST)
    return cost
