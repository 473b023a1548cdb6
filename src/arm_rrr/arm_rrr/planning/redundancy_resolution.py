"""The joint accelerations that make the rrr arm follow the square task at one instant (eqs 23-29, 41-56).

Local resolution (cases 1, 2). Only (x, y) is prescribed: one degree of redundancy, resolved at acceleration
level. With b = ẍ − J̇ q̇, h = c + k g and a weight W,

    q̈ = J_W⁺ b − (I − J_W⁺ J) M⁻¹ h,   J_W⁺ = W⁻¹ Jᵀ (J W⁻¹ Jᵀ)⁻¹,

evaluated as q̈ = J_W⁺ (b + J M⁻¹ h) − M⁻¹ h (the same expression, fewer products). W = M (case 1,
``local_weighted``) minimises τᵀM⁻¹τ; W = M² (case 2, ``local_unweighted``) minimises τᵀτ (for k = 1).
k ∈ [0, 1] weights gravity in the null-space term.

Prescribed orientation (cases 3, 4: ``global_weighted``, ``global_unweighted``; case 5: ``nonredundant``). The
orientation α is prescribed too, so the arm is square: q̇ = J⁻¹ (ẋ, α̇), q̈ = J⁻¹ ((ẍ, α̈) − J̇ q̇) with the full
3×3 Jacobian.

Every function broadcasts over leading axes (a batch of rollouts).
"""
from __future__ import annotations

import numpy as np

from arm_rrr.model import (DEFAULT_PARAMS, RrrParams, coriolis, full_jacobian, full_jacobian_dot, gravity,
                           mass_matrix, task_jacobian, task_jacobian_dot)

LOCAL_METHODS = ("local_weighted", "local_unweighted")
SQUARE_METHODS = ("global_weighted", "global_unweighted", "nonredundant")


def matvec(a, v):
    """A v for stacks of matrices (..., n, m) and vectors (..., m) → (..., n)."""
    return (a @ v[..., None])[..., 0]


def local_acceleration(method: str, q, qd, xdd, k, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Joint accelerations q̈ [rad/s²] of the local resolution (eqs 51, 56) at the state (q, q̇) for the task
    acceleration ẍ (..., 2) [m/s²] (module docstring).

    k is a scalar or broadcasts over the leading axes. Non-finite where J W⁻¹ Jᵀ is singular (the arm stretched
    along the task).
    """
    if method not in LOCAL_METHODS:
        raise ValueError(f"local method must be one of {LOCAL_METHODS}, got {method!r}")
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    k = np.asarray(k, dtype=float)
    inertia_inv = np.linalg.inv(mass_matrix(q, params))
    jac = task_jacobian(q, params)
    weight_inv = inertia_inv if method == "local_weighted" else inertia_inv @ inertia_inv
    wjt = weight_inv @ np.swapaxes(jac, -1, -2)  # W⁻¹ Jᵀ (..., 3, 2)
    a = jac @ wjt  # J W⁻¹ Jᵀ (..., 2, 2)
    h = coriolis(q, qd, params) + k[..., None] * gravity(q, params)
    minv_h = matvec(inertia_inv, h)
    rhs = np.asarray(xdd, dtype=float) - matvec(task_jacobian_dot(q, qd, params), qd) + matvec(jac, minv_h)
    # Explicit 2×2 inverse: much cheaper than a batched solve in the 2001-step loop.
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    lam = np.stack([a[..., 1, 1] * rhs[..., 0] - a[..., 0, 1] * rhs[..., 1],
                    a[..., 0, 0] * rhs[..., 1] - a[..., 1, 0] * rhs[..., 0]], axis=-1) / det[..., None]
    return matvec(wjt, lam) - minv_h


def square_rates(q, x_dot, x_ddot, params: RrrParams = DEFAULT_PARAMS):
    """Joint rates (q̇, q̈) of the arm with the orientation prescribed, from the pose rates x = (x_e, y_e, α)
    (..., 3): q̇ = J⁻¹ ẋ, q̈ = J⁻¹ (ẍ − J̇ q̇) (eqs 23, 26, 29). Non-finite where J is singular."""
    jac = full_jacobian(q, params)
    x_dot = np.asarray(x_dot, dtype=float)
    x_ddot = np.asarray(x_ddot, dtype=float)
    try:
        qd = np.linalg.solve(jac, x_dot[..., None])[..., 0]
        qdd = np.linalg.solve(jac, (x_ddot - matvec(full_jacobian_dot(q, qd, params), qd))[..., None])[..., 0]
    except np.linalg.LinAlgError:  # exactly singular somewhere in a batch: nan there, keep the rest
        qd = _solve_each(jac, x_dot)
        qdd = _solve_each(jac, x_ddot - matvec(full_jacobian_dot(q, qd, params), qd))
    return qd, qdd


def _solve_each(a, b):
    """a⁻¹ b for stacks of 3×3 systems, one at a time: NaN for a singular one."""
    lead = np.broadcast_shapes(a.shape[:-2], b.shape[:-1])
    flat_a = np.broadcast_to(a, lead + (3, 3)).reshape(-1, 3, 3)
    flat_b = np.broadcast_to(b, lead + (3,)).reshape(-1, 3)
    result = np.full(flat_b.shape, np.nan)
    for i in range(flat_a.shape[0]):
        try:
            result[i] = np.linalg.solve(flat_a[i], flat_b[i])
        except np.linalg.LinAlgError:
            pass
    return result.reshape(lead + (3,))
