"""The planned trajectory of one redundancy resolution of the rrr arm, every input given.

``plan`` is what the `rrr_reference` node calls at start and what ``arm_rrr.planning.case_runner.run_case``
calls for a case's settled inputs, so a reference that re-plans from its parameters hands out the planner's
samples bit for bit. Every start is the inverse kinematics of vertex 1 at the orientation α_1A with the elbow
sin θ2 > 0, at rest; that pose is reachable only for α_1A ∈ [−24.295°, 114.295°] (a ValueError names the range).
"""
from __future__ import annotations

import numpy as np

from arm_rrr.model import DEFAULT_PARAMS, RrrParams, inverse_kinematics
from arm_rrr.parameters import model_from_config
from arm_rrr.planning.redundancy_resolution import LOCAL_METHODS, SQUARE_METHODS
from arm_rrr.planning.rollouts import Rollout, rollout_local, rollout_square
from arm_rrr.planning.square_task import DT, PATH_DURATION, SQUARE_VERTICES, time_grid
from arm_rrr.planning.trajectory import PlannedTrajectory


def _first(t, rollout: Rollout) -> PlannedTrajectory:
    return PlannedTrajectory(t=t, q=rollout.q[0], qd=rollout.qd[0], qdd=rollout.qdd[0], tau=rollout.tau[0])


def simulate_local(method: str, k: float, alpha_1a: float, params: RrrParams = DEFAULT_PARAMS, *,
                   dt: float = DT, duration: float = PATH_DURATION) -> PlannedTrajectory:
    """Local resolution (case 1: ``local_weighted``, case 2: ``local_unweighted``) with gravity weight k ∈ [0, 1]
    and initial orientation α_1A [rad]; dt, duration [s]."""
    if not 0.0 <= k <= 1.0:
        raise ValueError(f"k must lie in [0, 1], got {k}")
    x1, y1 = SQUARE_VERTICES[0]
    q0 = inverse_kinematics(x1, y1, alpha_1a, params)
    t = time_grid(dt, duration)
    return _first(t, rollout_local(method, np.array([k]), q0[None, :], params, t))


def simulate_square(vertex_alphas, params: RrrParams = DEFAULT_PARAMS, *, dt: float = DT,
                    duration: float = PATH_DURATION) -> PlannedTrajectory:
    """The arm with α prescribed through the five vertex values [rad] (cases 3, 4 and 5); dt, duration [s].

    A path that leaves the workspace gives non-finite values from where it leaves.
    """
    vertex_alphas = np.asarray(vertex_alphas, dtype=float).reshape(5)
    x1, y1 = SQUARE_VERTICES[0]
    inverse_kinematics(x1, y1, vertex_alphas[0], params)  # raises with the reachable range
    t = time_grid(dt, duration)
    return _first(t, rollout_square(vertex_alphas[None, :], params, t))


def plan(method: str, k: float, alpha_1a: float, later_alphas, params: RrrParams = DEFAULT_PARAMS, *,
         dt: float = DT, duration: float = PATH_DURATION) -> PlannedTrajectory:
    """The trajectory of one resolution: gravity weight k (local methods), initial orientation α_1A [rad] and,
    for the square methods, the orientations at vertices 2, 3, 4, 1 (end) [rad]; dt, duration [s]."""
    if method in LOCAL_METHODS:
        return simulate_local(method, k, alpha_1a, params, dt=dt, duration=duration)
    if method not in SQUARE_METHODS:
        raise ValueError(f"method must be one of {LOCAL_METHODS + SQUARE_METHODS}, got {method!r}")
    vertex_alphas = np.concatenate([[alpha_1a], np.asarray(later_alphas, dtype=float).reshape(4)])
    return simulate_square(vertex_alphas, params, dt=dt, duration=duration)


def trajectory_from_config(c: dict) -> PlannedTrajectory:
    """The trajectory of an `rrr_reference` configuration (method, k, orientations, mass matrix, Ts, duration)."""
    return plan(c["method"], c["k"], c["alpha_1a"], c["later_alphas"], model_from_config(c, c["mass_matrix"]),
                dt=c["Ts"], duration=c["duration"])
