"""Square-path task and redundancy resolution for the planar RRR arm (system ``rrr``), pure numpy/scipy.

Source: G. C. de Oliveira's final project (UFSCar 2022; docs/sources.md), sections 2.5, 3 and 4, appendices F-I;
see docs/rrr.md.

Task. The end effector runs the square 1 (1.5, 1.5) → 2 (1.5, 2.0) → 3 (2.0, 2.0) → 4 (2.0, 1.5) → 1, each side in
T = 0.5 s as a quintic with zero end velocity and acceleration (eqs 36-40):

    p(t) = p0 + Δ (10 s³ − 15 s⁴ + 6 s⁵),  s = t / T.

Only (x, y) is prescribed: one degree of redundancy, resolved at acceleration level.

Local resolution (cases 1, 2; eqs 41-56). With b = ẍ − J̇ q̇, h = c + k g and a weight W,

    q̈ = J_W⁺ b − (I − J_W⁺ J) M⁻¹ h,   J_W⁺ = W⁻¹ Jᵀ (J W⁻¹ Jᵀ)⁻¹,

which we evaluate as q̈ = J_W⁺ (b + J M⁻¹ h) − M⁻¹ h (the same expression, fewer products). W = M (case 1)
minimises τᵀM⁻¹τ; W = M² (case 2) minimises τᵀτ (for k = 1). k ∈ [0, 1] weights gravity in the null-space term;
the initial configuration is the inverse kinematics of vertex 1 at the orientation α_1A (elbow sin θ2 > 0), at
rest. That pose is reachable only for α_1A ∈ [−24.295°, 114.295°].

Global resolution (cases 3, 4) and the non-redundant arm (case 5). The orientation α is prescribed too, as a
quintic per side through five vertex values (α at the end of a side starts the next; α_1A ≠ α_1D); the arm is then
square and q̇ = J⁻¹ (ẋ, α̇), q̈ = J⁻¹ ((ẍ, α̈) − J̇ q̇) with the full 3×3 Jacobian (eqs 23, 26, 29). Cases 3/4
optimise the five vertex values for the mean of √(τᵀM⁻¹τ) resp. √(τᵀτ); case 5 uses (α_1A, 60°, 45°, 22.5°, 18°).

Integration (as the source, dt = 1 ms, t = 0 … 2 s, 2001 samples). At sample n the accelerations and the torque
τ_n = M q̈_n + c + g come from the state (q_n, q̇_n), using the *current* joint velocities in c and J̇ (the printed
loop of appendix F evaluates them with velocities that are never updated, i.e. zero; that is a bug, and the
published table is reproduced only with the current ones). Local cases follow the printed update order:
q̇_{n+1} = q̇_n + dt q̈_n, then q_{n+1} = q_n + dt q̇_{n+1} (semi-implicit Euler; plain explicit Euler gives
E = 51.01 instead of 51.03 for case 1a with the published M, also within 0.5 %). The square cases integrate
q_{n+1} = q_n + dt q̇_n with q̇_n = J(q_n)⁻¹ ẋ_n (eq 27 on eq 26, explicit Euler).

Metrics (Table 4, eq 60): E = mean over samples of √(τᵀτ) [N m]; ‖τ_i‖∞ = max |τ_i| per joint.

Optimisation (section 3; appendices H, I use MATLAB ``ga`` then ``fmincon``/SQP): scipy ``differential_evolution``
(seeded, vectorised: one batched rollout per generation) then ``minimize(method="SLSQP")`` from its best point,
gradient by batched forward differences. Bounds k ∈ [0, 1], α ∈ [−π, π]. The objective of the local cases is E
(eqs 52, 53, both cases); case 3 the weighted mean, case 4 E. An unreachable start (or path) is not an error
inside the optimiser: it costs INFEASIBLE_COST · (1 + distance), graded by how far outside the reachable set it is,
so the search is pushed back; a rollout that blows up (singular Jacobian) costs BLOWUP_COST.
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import math
import os
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, NamedTuple, Optional

import numpy as np

from arm_models.rrr.model import (
    DEFAULT_PARAMS,
    RrrParams,
    coriolis,
    full_jacobian,
    full_jacobian_dot,
    gravity,
    inverse_kinematics,
    mass_matrix,
    orientation_range,
    task_jacobian,
    task_jacobian_dot,
)

SQUARE_VERTICES = ((1.5, 1.5), (1.5, 2.0), (2.0, 2.0), (2.0, 1.5))
SIDE_DURATION = 0.5  # [s] per side (Table 3)
PATH_DURATION = 4 * SIDE_DURATION
DT = 1e-3  # [s] integration step of the source
CASE5_LATER_ALPHAS_DEG = (60.0, 45.0, 22.5, 18.0)  # vertices 2, 3, 4, 1 (end) of case 5 (section 4.2)

LOCAL_METHODS = ("local_weighted", "local_unweighted")
SQUARE_METHODS = ("global_weighted", "global_unweighted", "nonredundant")

INFEASIBLE_COST = 1.0e4  # [N m], far above any feasible E (~40-70 N m)
BLOWUP_COST = 1.0e5  # [N m], a rollout that produced non-finite torques
DEFAULT_POPULATION = 60  # DE members per generation when OptimiserSettings.popsize is None
CACHE_FILE = "rrr_optimum_cache.json"
CACHE_VERSION = 1  # bump when the rollout or the objective changes


# --------------------------------------------------------------------------------------------- task ---------------


def quintic(p0, p1, duration: float, t):
    """Rest-to-rest quintic from p0 to p1 over ``duration`` (eq 40), clamped outside [0, duration].

    Returns (p, ṗ, p̈) with p = p0 + Δ (10 s³ − 15 s⁴ + 6 s⁵), s = t / duration, Δ = p1 − p0; broadcasts.
    """
    p0 = np.asarray(p0, dtype=float)
    delta = np.asarray(p1, dtype=float) - p0
    s = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)
    position = p0 + delta * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
    velocity = delta * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / duration
    acceleration = delta * (60 * s - 180 * s ** 2 + 120 * s ** 3) / duration ** 2
    return position, velocity, acceleration


def _side_index(t):
    """Side (0..3) and local time of each t; t ≤ 0.5 s is side A as in appendix F (ends are at rest anyway)."""
    t = np.clip(np.asarray(t, dtype=float), 0.0, PATH_DURATION)
    side = np.clip(np.ceil(t / SIDE_DURATION - 1e-9).astype(int) - 1, 0, 3)
    return side, t - SIDE_DURATION * side


def square_path(t):
    """Task reference on the square at times t (...,) → (x, ẋ, ẍ), each (..., 2); held at vertex 1 outside [0, 2 s]."""
    vertices = np.asarray(SQUARE_VERTICES + SQUARE_VERTICES[:1], dtype=float)
    side, local_t = _side_index(t)
    return quintic(vertices[side], vertices[side + 1], SIDE_DURATION, local_t[..., None])


def orientation_profile(vertex_alphas, t):
    """Orientation α(t) through five vertex values (..., 5) [rad], a quintic per side → (α, α̇, α̈), each (..., N)."""
    vertex_alphas = np.asarray(vertex_alphas, dtype=float)
    if vertex_alphas.shape[-1] != 5:
        raise ValueError(f"need 5 vertex orientations (vertices 1, 2, 3, 4, 1), got shape {vertex_alphas.shape}")
    side, local_t = _side_index(t)
    return quintic(vertex_alphas[..., side], vertex_alphas[..., side + 1], SIDE_DURATION, local_t)


def time_grid(dt: float = DT, duration: float = PATH_DURATION) -> np.ndarray:
    """Sample times 0, dt, …, duration (2001 samples for the defaults)."""
    n = int(round(duration / dt))
    if n < 1 or abs(n * dt - duration) > 1e-9 * max(1.0, duration):
        raise ValueError(f"duration {duration} must be a positive multiple of dt {dt}")
    return np.linspace(0.0, duration, n + 1)


def case5_vertex_alphas(alpha_1a: float) -> np.ndarray:
    """Vertex orientations of case 5: (α_1A, 60°, 45°, 22.5°, 18°) [rad], α_1A in rad."""
    return np.concatenate([[alpha_1a], np.radians(CASE5_LATER_ALPHAS_DEG)])


# ------------------------------------------------------------------------------------------ results ---------------


@dataclass(frozen=True)
class PlannedTrajectory:
    """Open-loop joint trajectory of one resolution: samples t (N,), q, qd, qdd, tau (N, 3) (read-only arrays)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("t", "q", "qd", "qdd", "tau"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @property
    def E(self) -> float:
        """Mean over samples of √(τᵀτ) [N m] (eq 60)."""
        return torque_metrics(self.tau)[0]

    @property
    def tau_max(self) -> np.ndarray:
        """max |τ_i| per joint [N m]."""
        return torque_metrics(self.tau)[1]

    def index_at(self, t: float) -> int:
        """The sample nearest to time t, the first before the start and the last after the end (lockstep times
        fall on the grid, so a reference can hand out the samples themselves, not interpolations)."""
        dt = self.t[1] - self.t[0] if len(self.t) > 1 else 1.0
        return int(np.clip(round((float(t) - self.t[0]) / dt), 0, len(self.t) - 1))

    def interpolate(self, t):
        """(q, q̇, q̈, τ) at time(s) t by linear interpolation between samples, held outside the time span."""
        t = np.asarray(t, dtype=float)
        return tuple(
            np.stack([np.interp(t, self.t, series[:, j]) for j in range(3)], axis=-1)
            for series in (self.q, self.qd, self.qdd, self.tau))


def torque_metrics(tau):
    """E = mean √(τᵀτ) and ‖τ_i‖∞ = max |τ_i| per joint for torques (..., N, 3) → (E (...), tau_max (..., 3))."""
    tau = np.asarray(tau, dtype=float)
    return np.mean(np.linalg.norm(tau, axis=-1), axis=-1), np.max(np.abs(tau), axis=-2)


def weighted_torque_metric(q, tau, params: RrrParams = DEFAULT_PARAMS):
    """Mean over samples of √(τᵀ M(q)⁻¹ τ) [case 3 objective] for q, tau (..., N, 3)."""
    tau = np.asarray(tau, dtype=float)
    solved = np.linalg.solve(mass_matrix(q, params), tau[..., None])[..., 0]
    return np.mean(np.sqrt(np.maximum(np.sum(tau * solved, axis=-1), 0.0)), axis=-1)


# ------------------------------------------------------------------------------------------ rollouts --------------


def _matvec(a, v):
    return (a @ v[..., None])[..., 0]


def local_acceleration(method: str, q, qd, xdd, k, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Joint accelerations of the local resolution (eqs 51, 56) at state (q, q̇) for task acceleration ẍ (..., 2).

    q̈ = J_W⁺ (ẍ − J̇ q̇ + J M⁻¹ h) − M⁻¹ h with h = c + k g, W = M (``local_weighted``, case 1) or
    W = M² (``local_unweighted``, case 2); k is a scalar or broadcasts over the leading axes. Non-finite where
    J W⁻¹ Jᵀ is singular (the arm is stretched along the task).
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
    minv_h = _matvec(inertia_inv, h)
    rhs = np.asarray(xdd, dtype=float) - _matvec(task_jacobian_dot(q, qd, params), qd) + _matvec(jac, minv_h)
    # Explicit 2×2 inverse: much cheaper than a batched solve in the 2001-step loop.
    det = a[..., 0, 0] * a[..., 1, 1] - a[..., 0, 1] * a[..., 1, 0]
    lam = np.stack([a[..., 1, 1] * rhs[..., 0] - a[..., 0, 1] * rhs[..., 1],
                    a[..., 0, 0] * rhs[..., 1] - a[..., 1, 0] * rhs[..., 0]], axis=-1) / det[..., None]
    return _matvec(wjt, lam) - minv_h


def square_rates(q, x_dot, x_ddot, params: RrrParams = DEFAULT_PARAMS):
    """Joint rates of the arm with the orientation prescribed: x = (x_e, y_e, α) rates (..., 3) →
    q̇ = J⁻¹ ẋ, q̈ = J⁻¹ (ẍ − J̇ q̇) with the full 3×3 Jacobian (eqs 23, 26, 29). Non-finite where J is singular."""
    jac = full_jacobian(q, params)
    x_dot = np.asarray(x_dot, dtype=float)
    x_ddot = np.asarray(x_ddot, dtype=float)
    try:
        qd = np.linalg.solve(jac, x_dot[..., None])[..., 0]
        qdd = np.linalg.solve(jac, (x_ddot - _matvec(full_jacobian_dot(q, qd, params), qd))[..., None])[..., 0]
    except np.linalg.LinAlgError:  # exactly singular somewhere in a batch: nan there, keep the rest
        qd = _solve_each(jac, x_dot)
        qdd = _solve_each(jac, x_ddot - _matvec(full_jacobian_dot(q, qd, params), qd))
    return qd, qdd


def _solve_each(a, b):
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


def _rollout_local(method: str, k, q0, params: RrrParams, t):
    """Batched local resolution: k (S,), q0 (S, 3) at rest → q, qd, qdd, tau (S, N, 3)."""
    k = np.asarray(k, dtype=float)
    q = np.array(q0, dtype=float)
    qd = np.zeros_like(q)
    _, _, xdd_ref = square_path(t)
    dt = t[1] - t[0]
    n_batch, n_samples = q.shape[0], len(t)
    out = {name: np.empty((n_batch, n_samples, 3)) for name in ("q", "qd", "qdd", "tau")}
    with np.errstate(all="ignore"):  # a singular rollout gives nan; the caller penalises it
        for n in range(n_samples):
            qdd = local_acceleration(method, q, qd, xdd_ref[n], k, params)
            out["q"][:, n], out["qd"][:, n], out["qdd"][:, n] = q, qd, qdd
            out["tau"][:, n] = (_matvec(mass_matrix(q, params), qdd) + coriolis(q, qd, params)
                                + gravity(q, params))
            qd = qd + dt * qdd
            q = q + dt * qd  # with the updated velocity, as the printed loop
    return out


def _rollout_square(vertex_alphas, params: RrrParams, t):
    """Batched non-redundant rollout with α prescribed: vertex_alphas (S, 5) → q, qd, qdd, tau (S, N, 3)."""
    vertex_alphas = np.asarray(vertex_alphas, dtype=float)
    _, xd_ref, xdd_ref = square_path(t)
    _, alpha_d, alpha_dd = orientation_profile(vertex_alphas, t)  # (S, N)
    x1, y1 = SQUARE_VERTICES[0]
    q = inverse_kinematics(x1, y1, vertex_alphas[:, 0], params)
    dt = t[1] - t[0]
    n_batch, n_samples = q.shape[0], len(t)
    x_dot = np.empty((n_batch, 3))
    x_ddot = np.empty((n_batch, 3))
    out = {name: np.empty((n_batch, n_samples, 3)) for name in ("q", "qd", "qdd", "tau")}
    with np.errstate(all="ignore"):
        for n in range(n_samples):
            x_dot[:, :2], x_dot[:, 2] = xd_ref[n], alpha_d[:, n]
            x_ddot[:, :2], x_ddot[:, 2] = xdd_ref[n], alpha_dd[:, n]
            qd, qdd = square_rates(q, x_dot, x_ddot, params)
            out["q"][:, n], out["qd"][:, n], out["qdd"][:, n] = q, qd, qdd
            out["tau"][:, n] = (_matvec(mass_matrix(q, params), qdd) + coriolis(q, qd, params)
                                + gravity(q, params))
            q = q + dt * qd  # explicit Euler on q̇ = J⁻¹ẋ (eq 27)
    return out


def _to_trajectory(t, rollout, index: int, meta: dict) -> PlannedTrajectory:
    return PlannedTrajectory(t=t, q=rollout["q"][index], qd=rollout["qd"][index], qdd=rollout["qdd"][index],
                             tau=rollout["tau"][index], meta=meta)


def simulate_local(method: str, k: float, alpha_1a: float, params: RrrParams = DEFAULT_PARAMS, *,
                   dt: float = DT, duration: float = PATH_DURATION) -> PlannedTrajectory:
    """Local resolution (case 1: ``local_weighted``, case 2: ``local_unweighted``) with gravity weight k and
    initial orientation α_1A [rad]. Raises ValueError (naming the reachable range) if α_1A is unreachable."""
    if not 0.0 <= k <= 1.0:
        raise ValueError(f"k must lie in [0, 1], got {k}")
    x1, y1 = SQUARE_VERTICES[0]
    q0 = inverse_kinematics(x1, y1, alpha_1a, params)
    t = time_grid(dt, duration)
    rollout = _rollout_local(method, np.array([k]), q0[None, :], params, t)
    meta = {"method": method, "k": float(k), "alpha_1a": float(alpha_1a), "mass_matrix": params.mass_matrix}
    return _to_trajectory(t, rollout, 0, meta)


def simulate_square(vertex_alphas, params: RrrParams = DEFAULT_PARAMS, *, dt: float = DT,
                    duration: float = PATH_DURATION, method: str = "nonredundant") -> PlannedTrajectory:
    """Non-redundant rollout with α through the five vertex values [rad] (cases 3, 4 and 5).

    Raises ValueError if the start pose is unreachable; a path that leaves the workspace gives non-finite values.
    """
    vertex_alphas = np.asarray(vertex_alphas, dtype=float).reshape(5)
    x1, y1 = SQUARE_VERTICES[0]
    inverse_kinematics(x1, y1, vertex_alphas[0], params)  # raises with the reachable range
    t = time_grid(dt, duration)
    rollout = _rollout_square(vertex_alphas[None, :], params, t)
    meta = {"method": method, "vertex_alphas": vertex_alphas.tolist(), "mass_matrix": params.mass_matrix}
    return _to_trajectory(t, rollout, 0, meta)


def plan(method: str, k: float, alpha_1a: float, later_alphas, params: RrrParams = DEFAULT_PARAMS, *,
         dt: float = DT, duration: float = PATH_DURATION) -> PlannedTrajectory:
    """The trajectory of one resolution with every input given: gravity weight k (local methods), initial
    orientation α_1A [rad] and, for the square methods, the orientations at vertices 2, 3, 4, 1 (end) [rad].

    Calls exactly what ``run_case`` calls for the same inputs, so a reference node that re-plans from its
    parameters hands out the planner's samples bit for bit.
    """
    if method in LOCAL_METHODS:
        return simulate_local(method, k, alpha_1a, params, dt=dt, duration=duration)
    if method not in SQUARE_METHODS:
        raise ValueError(f"method must be one of {LOCAL_METHODS + SQUARE_METHODS}, got {method!r}")
    vertex_alphas = np.concatenate([[alpha_1a], np.asarray(later_alphas, dtype=float).reshape(4)])
    return simulate_square(vertex_alphas, params, dt=dt, duration=duration, method=method)


# ------------------------------------------------------------------------------------- objectives -----------------


def _angle_outside(alpha, lo: float, hi: float):
    """Angular distance [rad] of α from the interval [lo, hi] on the circle (0 inside)."""
    alpha = np.asarray(alpha, dtype=float)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    offset = np.abs(np.arctan2(np.sin(alpha - centre), np.cos(alpha - centre)))
    return np.maximum(offset - half, 0.0)


def _path_wrist_violation(vertex_alphas, params: RrrParams, t):
    """Largest overshoot [m] of the wrist distance outside [|l1−l2|, l1+l2] along the prescribed pose path (S,)."""
    x_ref, _, _ = square_path(t)
    alpha, _, _ = orientation_profile(vertex_alphas, t)
    l3 = params.lengths[2]
    wrist = np.hypot(x_ref[:, 0] - l3 * np.cos(alpha), x_ref[:, 1] - l3 * np.sin(alpha))
    r_min, r_max = params.wrist_range
    return np.max(np.maximum(wrist - r_max, r_min - wrist).clip(min=0.0), axis=-1)


def local_objective(method: str, k, alpha_1a, params: RrrParams = DEFAULT_PARAMS, *, dt: float = DT,
                    duration: float = PATH_DURATION) -> np.ndarray:
    """E (eqs 52, 53) of local rollouts for arrays k (S,), α_1A (S,) [rad], penalised where infeasible.

    An unreachable α_1A costs INFEASIBLE_COST · (1 + angular distance [rad] to the reachable interval).
    """
    k, alpha_1a = np.broadcast_arrays(np.atleast_1d(np.asarray(k, dtype=float)),
                                      np.atleast_1d(np.asarray(alpha_1a, dtype=float)))
    x1, y1 = SQUARE_VERTICES[0]
    lo, hi = orientation_range(x1, y1, params)
    outside = _angle_outside(alpha_1a, lo, hi)
    cost = INFEASIBLE_COST * (1.0 + outside)
    feasible = outside == 0.0
    if np.any(feasible):
        q0 = inverse_kinematics(x1, y1, alpha_1a[feasible], params)
        rollout = _rollout_local(method, k[feasible], q0, params, time_grid(dt, duration))
        energy = torque_metrics(rollout["tau"])[0]
        cost[feasible] = np.where(np.isfinite(energy), energy, BLOWUP_COST)
    return cost


def square_objective(method: str, vertex_alphas, params: RrrParams = DEFAULT_PARAMS, *, dt: float = DT,
                     duration: float = PATH_DURATION) -> np.ndarray:
    """Objective of the prescribed-orientation rollouts for vertex_alphas (S, 5) [rad]:
    mean √(τᵀM⁻¹τ) for ``global_weighted`` (case 3), mean √(τᵀτ) otherwise (case 4, and case 5's E).

    A pose path that leaves the workspace costs INFEASIBLE_COST · (1 + overshoot / l3).
    """
    vertex_alphas = np.atleast_2d(np.asarray(vertex_alphas, dtype=float))
    t = time_grid(dt, duration)
    overshoot = _path_wrist_violation(vertex_alphas, params, t)
    cost = INFEASIBLE_COST * (1.0 + overshoot / params.lengths[2])
    feasible = overshoot == 0.0
    if np.any(feasible):
        rollout = _rollout_square(vertex_alphas[feasible], params, t)
        if method == "global_weighted":
            value = weighted_torque_metric(rollout["q"], rollout["tau"], params)
        else:
            value = torque_metrics(rollout["tau"])[0]
        cost[feasible] = np.where(np.isfinite(value), value, BLOWUP_COST)
    return cost


# ---------------------------------------------------------------------------------------- Table 4 -----------------


class Table4Case(NamedTuple):
    """One row of the source's Table 4: resolution method, fixed k (None: optimised or not applicable), fixed
    α_1A in degrees (None: optimised), and what the optimiser varies ((), ("k",), ("alpha_1a",), …)."""

    method: str
    k: Optional[float]
    alpha_1a_deg: Optional[float]
    optimise: tuple


def _local_rows(prefix: str, method: str) -> dict:
    # Section 3.1 lists four situations (k = 0 / optimised × α_1A fixed / optimised); Table 4 has eight letters.
    # Certain: a (k = 0, α_1A = 0°, visible row) and h (k and α_1A optimised, appendices F-I). Inferred, UNCERTAIN:
    # b-f pair k = 0 / k optimised at the fixed α_1A = 0°, 15°, 30° (the only fixed values the text names, those of
    # case 5), and g = k = 0 with α_1A optimised. Figure 10 shows c-f but not b: consistent with this reading, since
    # our optimum for 1b/2b is k = 0, i.e. the same run as 1a/2a.
    return {
        f"{prefix}a": Table4Case(method, 0.0, 0.0, ()),
        f"{prefix}b": Table4Case(method, None, 0.0, ("k",)),
        f"{prefix}c": Table4Case(method, 0.0, 15.0, ()),
        f"{prefix}d": Table4Case(method, None, 15.0, ("k",)),
        f"{prefix}e": Table4Case(method, 0.0, 30.0, ()),
        f"{prefix}f": Table4Case(method, None, 30.0, ("k",)),
        f"{prefix}g": Table4Case(method, 0.0, None, ("alpha_1a",)),
        f"{prefix}h": Table4Case(method, None, None, ("k", "alpha_1a")),
    }


TABLE4_CASES = {
    **_local_rows("1", "local_weighted"),
    **_local_rows("2", "local_unweighted"),
    "3": Table4Case("global_weighted", None, None, ("vertex_alphas",)),
    "4": Table4Case("global_unweighted", None, None, ("vertex_alphas",)),
    "5a": Table4Case("nonredundant", None, 0.0, ()),
    "5b": Table4Case("nonredundant", None, 15.0, ()),
    "5c": Table4Case("nonredundant", None, 30.0, ()),
}

# The published rows that are not held out (docs/sources.md): E, max|τ1|, max|τ2|, max|τ3| [N m].
TABLE4_PUBLISHED = {
    "1a": (51.03, 82.63, 32.31, 8.77),
    "2a": (48.63, 50.33, 30.00, 8.71),
    "5a": (66.65, 178.82, 28.20, 8.26),
}


class OptimisationProgress(NamedTuple):
    """What the progress callback receives: stage "start" (before DE's first generation), "de" (per
    generation), "slsqp" (start), "done", or "cached" (the optimum came from the cache). ``generations``: DE's
    most generations (it may converge sooner), for an estimate of the time left."""

    case: str
    stage: str
    iteration: int
    best_x: tuple
    best_cost: float
    elapsed_s: float
    generations: int = 0


class OptimisationInterrupted(Exception):
    """``should_stop`` answered True between two generations (or SLSQP iterations): nothing was cached."""

    def __init__(self, case: str, stage: str, iteration: int, generations: int, best_cost: float,
                 elapsed_s: float):
        where = (f"after DE generation {iteration} of at most {generations}" if stage == "de"
                 else f"in SLSQP after iteration {iteration}")
        super().__init__(f"case {case}: optimisation stopped {where} ({elapsed_s:.1f} s, best cost so far "
                         f"{best_cost:.4f} N m)")
        self.case, self.stage, self.iteration, self.generations = case, stage, iteration, generations
        self.best_cost, self.elapsed_s = best_cost, elapsed_s


@dataclass(frozen=True)
class CaseResult:
    """A Table 4 case run: its trajectory and metrics; the optimised variables when the case optimises."""

    name: str
    case: Table4Case
    trajectory: PlannedTrajectory
    k: Optional[float]
    alpha_1a: Optional[float]  # [rad]
    vertex_alphas: Optional[tuple]  # [rad], square cases
    objective: Optional[float]  # optimised cost (None when nothing is optimised)
    n_evaluations: int
    wall_s: float
    from_cache: bool

    @property
    def E(self) -> float:
        return self.trajectory.E

    @property
    def tau_max(self) -> np.ndarray:
        return self.trajectory.tau_max


@dataclass(frozen=True)
class OptimiserSettings:
    """Differential evolution (seeded) then SLSQP.

    maxiter: DE generations; popsize: scipy's multiplier of the number of variables, None for about
    ``population`` members whatever the dimension (one batched rollout per generation costs ~0.4-0.9 s for
    20-150 members); strategy: DE strategy; tol: DE's relative convergence tolerance; polish_maxiter: SLSQP
    iterations. "rand1bin" rather than scipy's greedy "best1bin": the local cases' landscape is rugged and its
    best valley (α_1A within ~0.5° of the reachable bound −24.295°) is narrow; with 60 members best1bin often
    settled in another basin (case 1h: E ≈ 45 against ≈ 37-38), rand1bin found the valley for every seed tried.
    """

    maxiter: int = 40
    popsize: Optional[int] = None
    population: int = DEFAULT_POPULATION
    strategy: str = "rand1bin"
    seed: int = 0
    tol: float = 1e-3
    polish: bool = True
    polish_maxiter: int = 30

    def popsize_for(self, n_vars: int) -> int:
        if self.popsize is not None:
            return int(self.popsize)
        return max(2, math.ceil(self.population / n_vars))


def _cache_key(payload: dict) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _cache_load(cache_dir, key):
    if cache_dir is None:
        return None
    path = Path(cache_dir) / CACHE_FILE
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text()).get(key)
    except (OSError, ValueError):
        return None  # a corrupt cache is only a lost speed-up


def _cache_store(cache_dir, key, record):
    if cache_dir is None:
        return
    directory = Path(cache_dir)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / CACHE_FILE
    # Runs of a sweep store in parallel: the read-modify-write holds a lock so no entry is lost.
    with open(directory / f".{CACHE_FILE}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            table = json.loads(path.read_text()) if path.exists() else {}
        except (OSError, ValueError):
            table = {}
        table[key] = record
        # Write then rename so a killed run never leaves half a file.
        handle, tmp = tempfile.mkstemp(dir=directory, prefix=".rrr_cache_", suffix=".json")
        with os.fdopen(handle, "w") as stream:
            json.dump(table, stream, indent=1, sort_keys=True)
        os.replace(tmp, path)


def _minimise(batched_cost, bounds, settings: OptimiserSettings, case_name: str, progress, should_stop=None):
    """DE (vectorised) then SLSQP with batched forward-difference gradients. Returns (x, cost, nfev).

    should_stop(): asked after every DE generation and SLSQP iteration; True raises OptimisationInterrupted."""
    start = time.perf_counter()
    counter = {"nfev": 0}

    def cost_columns(columns):  # DE's vectorised call: columns (n_vars, S)
        values = batched_cost(np.asarray(columns, dtype=float).T)
        counter["nfev"] += values.size
        return values

    def report(stage, iteration, x, value):
        if progress is not None:
            progress(OptimisationProgress(case_name, stage, iteration, tuple(float(v) for v in x), float(value),
                                          time.perf_counter() - start, settings.maxiter))

    def stop_here(stage, iteration, value):
        if should_stop is not None and should_stop():
            raise OptimisationInterrupted(case_name, stage, iteration, settings.maxiter, float(value),
                                          time.perf_counter() - start)

    generation = {"n": 0}

    def on_generation(intermediate_result):
        generation["n"] += 1
        report("de", generation["n"], intermediate_result.x, intermediate_result.fun)
        stop_here("de", generation["n"], intermediate_result.fun)

    report("start", 0, (), math.nan)
    # scipy.optimize (~0.4 s) where an optimisation runs, not in every process that lists the systems
    from scipy.optimize import differential_evolution, minimize

    de = differential_evolution(cost_columns, bounds, maxiter=settings.maxiter,
                                popsize=settings.popsize_for(len(bounds)), strategy=settings.strategy,
                                tol=settings.tol, rng=np.random.default_rng(settings.seed), polish=False,
                                vectorized=True, updating="deferred", callback=on_generation)
    best_x, best_cost = np.asarray(de.x, dtype=float), float(de.fun)
    if settings.polish and best_cost < INFEASIBLE_COST:
        report("slsqp", 0, best_x, best_cost)
        lower = np.array([b[0] for b in bounds])
        upper = np.array([b[1] for b in bounds])

        def cost_and_gradient(x):
            # One batched rollout for f(x) and the n forward differences (steps pointing into the box).
            step = 1e-6 * np.maximum(1.0, np.abs(x))
            step = np.where(x + step > upper, -step, step)
            points = np.vstack([x, x + np.diag(step)])
            values = batched_cost(points)
            counter["nfev"] += values.size
            return values[0], (values[1:] - values[0]) / step

        iterations = {"n": 0}

        def on_iteration(_x):
            iterations["n"] += 1
            stop_here("slsqp", iterations["n"], best_cost)

        polished = minimize(cost_and_gradient, best_x, jac=True, method="SLSQP", bounds=bounds,
                            callback=on_iteration, options={"maxiter": settings.polish_maxiter, "ftol": 1e-9})
        polished_x = np.clip(np.asarray(polished.x, dtype=float), lower, upper)
        polished_cost = float(batched_cost(polished_x[None, :])[0])
        counter["nfev"] += 1
        if polished_cost < best_cost:  # SLSQP may stop worse on a penalised edge; keep the best seen
            best_x, best_cost = polished_x, polished_cost
    report("done", generation["n"], best_x, best_cost)
    return best_x, best_cost, counter["nfev"]


def run_case(name: str, params: RrrParams = DEFAULT_PARAMS, *, settings: OptimiserSettings = OptimiserSettings(),
             alpha_1a_deg: Optional[float] = None, k: Optional[float] = None, cache_dir=None,
             progress: Optional[Callable[[OptimisationProgress], None]] = None, dt: float = DT,
             duration: float = PATH_DURATION, should_stop: Optional[Callable[[], bool]] = None) -> CaseResult:
    """Run one Table 4 case (``TABLE4_CASES``), optimising what the case optimises.

    ``alpha_1a_deg`` / ``k`` override the table's fixed values (a user-given unreachable α_1A raises ValueError
    naming the reachable range; overriding what the case optimises is a ValueError too). ``cache_dir``: directory
    of a JSON cache (``CACHE_FILE``) of optimum results keyed by a SHA-256 of every input (default None: no
    cache). ``progress``: called with an ``OptimisationProgress`` per DE generation, at the SLSQP start and at
    the end (or once, "cached"). ``should_stop``: asked between generations; True raises
    ``OptimisationInterrupted`` and caches nothing.
    """
    if name not in TABLE4_CASES:
        raise ValueError(f"unknown case {name!r}; known: {sorted(TABLE4_CASES)}")
    case = TABLE4_CASES[name]
    if k is not None and (case.method not in LOCAL_METHODS or "k" in case.optimise):
        raise ValueError(f"case {name} has no fixed k to override")
    if alpha_1a_deg is not None and ("alpha_1a" in case.optimise or "vertex_alphas" in case.optimise):
        raise ValueError(f"case {name} optimises the orientation; alpha_1a_deg cannot be given")
    alpha_deg = case.alpha_1a_deg if alpha_1a_deg is None else float(alpha_1a_deg)
    k_fixed = case.k if k is None else float(k)
    x1, y1 = SQUARE_VERTICES[0]
    if alpha_deg is not None and "alpha_1a" not in case.optimise:
        inverse_kinematics(x1, y1, math.radians(alpha_deg), params)  # raises with the reachable range
    if k_fixed is not None and not 0.0 <= k_fixed <= 1.0:
        raise ValueError(f"k must lie in [0, 1], got {k_fixed}")
    start = time.perf_counter()

    if not case.optimise:
        if case.method in LOCAL_METHODS:
            trajectory = simulate_local(case.method, k_fixed, math.radians(alpha_deg), params, dt=dt,
                                        duration=duration)
            return CaseResult(name, case, trajectory, k_fixed, math.radians(alpha_deg), None, None, 1,
                              time.perf_counter() - start, False)
        alphas = case5_vertex_alphas(math.radians(alpha_deg))
        trajectory = simulate_square(alphas, params, dt=dt, duration=duration, method=case.method)
        return CaseResult(name, case, trajectory, None, float(alphas[0]), tuple(alphas.tolist()), None, 1,
                          time.perf_counter() - start, False)

    if case.method in LOCAL_METHODS:
        names = [v for v in ("k", "alpha_1a") if v in case.optimise]
        bounds = [(0.0, 1.0) if v == "k" else (-math.pi, math.pi) for v in names]

        def unpack(x):
            x = np.atleast_2d(x)
            k_values = x[:, names.index("k")] if "k" in names else np.full(len(x), k_fixed)
            a_values = (x[:, names.index("alpha_1a")] if "alpha_1a" in names
                        else np.full(len(x), math.radians(alpha_deg)))
            return k_values, a_values

        def batched_cost(x):
            k_values, a_values = unpack(x)
            return local_objective(case.method, k_values, a_values, params, dt=dt, duration=duration)
    else:
        bounds = [(-math.pi, math.pi)] * 5

        def batched_cost(x):
            return square_objective(case.method, x, params, dt=dt, duration=duration)

    key = _cache_key({"version": CACHE_VERSION, "case": name, "table": list(case), "alpha_1a_deg": alpha_deg,
                      "k": k_fixed, "params": asdict(params), "settings": asdict(settings), "dt": dt,
                      "duration": duration})
    record = _cache_load(cache_dir, key)
    from_cache = record is not None
    if from_cache:
        best_x, best_cost, nfev = np.asarray(record["x"], dtype=float), float(record["cost"]), 0
        if progress is not None:
            progress(OptimisationProgress(name, "cached", 0, tuple(best_x.tolist()), best_cost, 0.0))
    else:
        best_x, best_cost, nfev = _minimise(batched_cost, bounds, settings, name, progress, should_stop)
    wall = time.perf_counter() - start
    if not from_cache:
        _cache_store(cache_dir, key, {"x": best_x.tolist(), "cost": best_cost, "nfev": nfev, "wall_s": wall,
                                      "case": name})

    if best_cost >= INFEASIBLE_COST:
        raise RuntimeError(f"case {name}: the optimiser found no feasible point (best cost {best_cost:g})")
    if case.method in LOCAL_METHODS:
        k_values, a_values = unpack(best_x)
        trajectory = simulate_local(case.method, float(k_values[0]), float(a_values[0]), params, dt=dt,
                                    duration=duration)
        return CaseResult(name, case, trajectory, float(k_values[0]), float(a_values[0]), None, best_cost, nfev,
                          wall, from_cache)
    trajectory = simulate_square(best_x, params, dt=dt, duration=duration, method=case.method)
    return CaseResult(name, case, trajectory, None, float(best_x[0]), tuple(best_x.tolist()), best_cost, nfev,
                      wall, from_cache)


def trajectory_from_config(c: dict) -> PlannedTrajectory:
    """The trajectory of an `rrr_reference` configuration (method, k, orientations, mass matrix, Ts, duration)."""
    from arm_models.rrr.parameters import model_from_config
    return plan(c["method"], c["k"], c["alpha_1a"], c["later_alphas"], model_from_config(c, c["mass_matrix"]),
                dt=c["Ts"], duration=c["duration"])
