"""The torque measures of the rrr source: Table 4's metrics (eq 60) and case 3's weighted objective.

    E = (1/N) Σ_n √(τ_nᵀ τ_n)            [N m]   mean torque norm over the N samples
    ‖τ_i‖∞ = max_n |τ_i,n|              [N m]   peak torque of each joint
    E_M = (1/N) Σ_n √(τ_nᵀ M(q_n)⁻¹ τ_n)          the mean the global weighted case minimises
"""
from __future__ import annotations

import numpy as np

from arm_rrr.model import DEFAULT_PARAMS, RrrParams, mass_matrix


def torque_metrics(tau):
    """E and ‖τ_i‖∞ of torques (..., N, 3) [N m] → (E (...), tau_max (..., 3))."""
    tau = np.asarray(tau, dtype=float)
    return np.mean(np.linalg.norm(tau, axis=-1), axis=-1), np.max(np.abs(tau), axis=-2)


def weighted_torque_metric(q, tau, params: RrrParams = DEFAULT_PARAMS):
    """E_M: the mean over samples of √(τᵀ M(q)⁻¹ τ) for q [rad], tau [N m] (..., N, 3) → (...)."""
    tau = np.asarray(tau, dtype=float)
    solved = np.linalg.solve(mass_matrix(q, params), tau[..., None])[..., 0]
    return np.mean(np.sqrt(np.maximum(np.sum(tau * solved, axis=-1), 0.0)), axis=-1)
