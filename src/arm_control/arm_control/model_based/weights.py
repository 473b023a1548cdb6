"""Design weights from the model alone, by documented rules (no gain is ever typed by hand).

Bryson's rule: Q = diag(1/x_max²), R = diag(1/u_max²), each x_max and u_max the largest acceptable value:

- a link's position: x_max = f · (upper_j − lower_j), f = `position_fraction` (default 1 %: an error of 1 % of
  the joint's range is worth the motor's peak current);
- a link's velocity: the joint's velocity limit;
- a rotor's position and velocity (an elastic joint's): weight 0. The specification is the links' motion, so a
  rigid arm and the same arm with springs answer to the same Q on the same link states, and as the springs
  stiffen the elastic design tends to the rigid one (weighting the rotors as their links would count each
  elastic joint's error twice there: θ → q). The rotors stay in the loop through the links: with k > 0 a rotor
  drives its link's acceleration, k (θ − q), so (A, Q) stays detectable and the Riccati solution stabilising;
- a motor current: u_max = τ_peak / (N k_t), with τ_peak = min(N k_t i_limit, the joint's effort limit)
  (`peak_torque`), the torque the drive can give and the joint may take;
- an integral of a link position error (integral action): x_max · T_i, T_i = `integral_time` [s].

The bandwidth rule for the PD and computed-torque laws is the same trade in one joint: ω_j² J_j e_max = τ_peak,
the stiffness that spends the peak torque on an error e_max = f · range (J_j the joint's inertia at the design
pose), and, on an elastic joint, no more than 0.2 √(k / M_jj): a fifth of the link's frequency on its spring, so
that the spring stays the faster dynamics the rigid law assumes.
"""
from __future__ import annotations

import numpy as np

from arm_common.parameters import ParameterError
from arm_control.model_based.protocol import ArmModel

POSITION_FRACTION = 0.01
INTEGRAL_TIME = 1.0        # s
ELASTIC_SEPARATION = 0.2   # the bandwidth's largest share of the link-on-spring frequency


def peak_torque(model: ArmModel) -> np.ndarray:
    """min(N k_t i_limit, effort limit of its joint) per motor [N·m]; ValueError for a motor with neither."""
    from_current = model.torque_per_current * model.current_limits
    effort = np.asarray(model.limits.effort, dtype=float)[list(model.motor_joint)]
    peak = np.fmin(from_current, np.where(np.isnan(effort), np.inf, effort))
    for name, value in zip(model.motor_names, peak):
        if not np.isfinite(value) or value <= 0.0:
            raise ValueError(f"motor {name!r}: no peak torque to design with (allowed: a finite current_limit "
                             f"in <arm:motor> or an effort limit on its joint)")
    return peak


def position_scale(model: ArmModel, position_fraction: float = POSITION_FRACTION) -> np.ndarray:
    """x_max of every link position: f · (upper − lower) [rad or m]."""
    model.require_limits(("lower", "upper"))
    return position_fraction * (np.asarray(model.limits.upper) - np.asarray(model.limits.lower))


def published_link(model: ArmModel) -> np.ndarray:
    """Per published joint, the link it belongs to (a rotor belongs to its motor's link)."""
    links = list(range(model.link_count))
    rotors = sorted((r, j) for j, r in zip(model.motor_joint, model.motor_rotor) if r is not None)
    return np.array(links + [j for _, j in rotors], dtype=int)


def bryson(model: ArmModel, position_fraction: float = POSITION_FRACTION) -> tuple[np.ndarray, np.ndarray]:
    """(Q, R) by Bryson's rule (module docstring), Q on the interleaved state: the links' positions and
    velocities weighted, the rotors' 0."""
    model.require_limits(("lower", "upper", "velocity"))
    n = model.link_count
    weight = np.zeros(2 * len(model.joint_names))
    weight[0:2 * n:2] = 1.0 / position_scale(model, position_fraction) ** 2
    weight[1:2 * n:2] = 1.0 / np.asarray(model.limits.velocity, dtype=float) ** 2
    u_max = peak_torque(model) / model.torque_per_current
    return np.diag(weight), np.diag(1.0 / u_max ** 2)


def bandwidths(model: ArmModel, q_design, position_fraction: float = POSITION_FRACTION) -> np.ndarray:
    """ω per motor [rad/s] by the module's bandwidth rule, for the inertias J_j at the pose q_design."""
    inertia = joint_inertias(model, q_design)
    j = list(model.motor_joint)
    omega = np.sqrt(peak_torque(model) / (inertia * position_scale(model, position_fraction)[j]))
    stiffness = np.asarray(model.stiffness, dtype=float)
    link_inertia = np.diag(model.mass(q_design))[j]
    cap = np.where(stiffness > 0.0, ELASTIC_SEPARATION * np.sqrt(stiffness / link_inertia), np.inf)
    return np.minimum(omega, cap)


def given_bandwidths(model: ArmModel, bandwidth) -> np.ndarray:
    """ω per motor [rad/s] as the `bandwidth` setting gives it: one value for every motor, or one per motor;
    ParameterError naming the setting for any other count (before numpy's broadcasting would refuse it)."""
    omega = np.asarray(bandwidth, dtype=float).reshape(-1)
    count = len(model.motor_names)
    if omega.size not in (1, count):
        raise ParameterError("bandwidth", omega.tolist(), f"one value, or {count} (one per motor: "
                             f"{', '.join(model.motor_names)}), or [] for the rule's")
    return np.broadcast_to(omega, (count,)).copy()


def joint_inertias(model: ArmModel, q_design) -> np.ndarray:
    """Per motor, the inertia it moves at low frequency: M_jj(q) plus its rotor's N² J_m when elastic (a rigid
    rotor is in M already)."""
    diagonal = np.diag(model.mass(q_design))[list(model.motor_joint)]
    elastic = np.array([r is not None for r in model.motor_rotor], dtype=bool)
    return diagonal + np.where(elastic, model.rotor_inertia, 0.0)
