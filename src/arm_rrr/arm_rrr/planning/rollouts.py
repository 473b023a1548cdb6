"""Batched open-loop rollouts of the rrr arm along the square task, integrated as the source does (appendix F).

The source integrates with dt = 1 ms over t = 0 … 2 s (2001 samples). At sample n the accelerations and the
torque τ_n = M q̈_n + c + g come from the state (q_n, q̇_n), using the *current* joint velocities in c and J̇ (the
printed loop evaluates them with velocities it never updates, i.e. zero; that is a bug, and the published table is
reproduced only with the current ones).

- Local cases follow the printed update order, q̇_{n+1} = q̇_n + dt q̈_n, then q_{n+1} = q_n + dt q̇_{n+1}
  (semi-implicit Euler; plain explicit Euler gives E = 51.01 instead of 51.03 for case 1a with the published M,
  also within 0.5 %).
- The square cases integrate q_{n+1} = q_n + dt q̇_n with q̇_n = J(q_n)⁻¹ ẋ_n (eq 27 on eq 26, explicit Euler).

A batch of S rollouts (one per optimiser candidate) runs as one loop over the samples. A rollout that meets a
singularity gives non-finite values from there on (the objectives penalise it).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from arm_rrr.model import RrrParams, coriolis, gravity, inverse_kinematics, mass_matrix
from arm_rrr.planning.redundancy_resolution import local_acceleration, matvec, square_rates
from arm_rrr.planning.square_task import SQUARE_VERTICES, orientation_profile, square_path


class Rollout(NamedTuple):
    """Joint samples of S rollouts: q [rad], qd [rad/s], qdd [rad/s²], tau [N m], each (S, N, 3)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray


def _empty(n_batch: int, n_samples: int) -> Rollout:
    return Rollout(*(np.empty((n_batch, n_samples, 3)) for _ in range(4)))


def _record(out: Rollout, n: int, q, qd, qdd, params: RrrParams) -> None:
    """Sample n of every rollout, with its inverse-dynamics torque τ = M q̈ + c + g (eq 35)."""
    out.q[:, n], out.qd[:, n], out.qdd[:, n] = q, qd, qdd
    out.tau[:, n] = matvec(mass_matrix(q, params), qdd) + coriolis(q, qd, params) + gravity(q, params)


def rollout_local(method: str, k, q0, params: RrrParams, t) -> Rollout:
    """Local resolution (``local_weighted`` or ``local_unweighted``) from rest: gravity weights k (S,), start
    poses q0 (S, 3) [rad], sample times t (N,) [s] on a uniform grid."""
    k = np.asarray(k, dtype=float)
    q = np.array(q0, dtype=float)
    qd = np.zeros_like(q)
    _, _, xdd_ref = square_path(t)
    dt = t[1] - t[0]
    out = _empty(q.shape[0], len(t))
    with np.errstate(all="ignore"):  # a singular rollout gives nan; the caller penalises it
        for n in range(len(t)):
            qdd = local_acceleration(method, q, qd, xdd_ref[n], k, params)
            _record(out, n, q, qd, qdd, params)
            qd = qd + dt * qdd
            q = q + dt * qd  # with the updated velocity, as the printed loop
    return out


def rollout_square(vertex_alphas, params: RrrParams, t) -> Rollout:
    """The arm with the orientation prescribed through the vertex values (S, 5) [rad], from the inverse
    kinematics of vertex 1 at rest, at sample times t (N,) [s] on a uniform grid."""
    vertex_alphas = np.asarray(vertex_alphas, dtype=float)
    _, xd_ref, xdd_ref = square_path(t)
    _, alpha_d, alpha_dd = orientation_profile(vertex_alphas, t)  # (S, N)
    x1, y1 = SQUARE_VERTICES[0]
    q = inverse_kinematics(x1, y1, vertex_alphas[:, 0], params)
    dt = t[1] - t[0]
    out = _empty(q.shape[0], len(t))
    x_dot = np.empty((q.shape[0], 3))
    x_ddot = np.empty((q.shape[0], 3))
    with np.errstate(all="ignore"):
        for n in range(len(t)):
            x_dot[:, :2], x_dot[:, 2] = xd_ref[n], alpha_d[:, n]
            x_ddot[:, :2], x_ddot[:, 2] = xdd_ref[n], alpha_dd[:, n]
            qd, qdd = square_rates(q, x_dot, x_ddot, params)
            _record(out, n, q, qd, qdd, params)
            q = q + dt * qd  # explicit Euler on q̇ = J⁻¹ẋ (eq 27)
    return out
