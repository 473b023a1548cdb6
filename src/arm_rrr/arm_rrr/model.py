"""Planar RRR arm (system ``rrr``): kinematics and rigid-body dynamics, pure numpy.

Source: G. C. de Oliveira's final project (UFSCar 2022; docs/sources.md), sections 2.4-2.5 and appendix F;
see docs/rrr.md.

Joints q = (θ1, θ2, θ3) are relative angles, each link i a bar of length l_i, thickness b, mass m_i, centre of
mass at lc_i = l_i/2 and inertia I_i = m_i (l_i² + b²)/12 (eq 33). Gravity g acts along −y. With
φ1 = θ1, φ2 = θ1+θ2, φ3 = θ1+θ2+θ3 (absolute link angles):

    x_e = Σ l_i cos φ_i,   y_e = Σ l_i sin φ_i,   α = φ3                               (eqs 7, 8)

Dynamics (eq 35):  τ = M(q) q̈ + c(q, q̇) + g(q).  With the constants

    β12 = l1 (m2 lc2 + m3 l2),   β23 = m3 l2 lc3,   β13 = m3 l1 lc3

the textbook inertia matrix is

    M11 = I1+I2+I3 + m1 lc1² + m2 (l1²+lc2²) + m3 (l1²+l2²+lc3²) + 2β12 cos θ2 + 2β23 cos θ3 + 2β13 cos(θ2+θ3)
    M12 = I2+I3 + m2 lc2² + m3 (l2²+lc3²) + β12 cos θ2 + 2β23 cos θ3 + β13 cos(θ2+θ3)
    M13 = I3 + m3 lc3² + β23 cos θ3 + β13 cos(θ2+θ3)
    M22 = I2+I3 + m2 lc2² + m3 (l2²+lc3²) + 2β23 cos θ3
    M23 = I3 + m3 lc3² + β23 cos θ3
    M33 = I3 + m3 lc3²

``mass_matrix="published"`` reproduces the source's appendix F, where the m3 bracket of M11 sits *inside* the m2
bracket: M11 = … + m2 (l1² + lc2² + 2 l1 lc2 cos θ2 + m3 (l1² + l2² + lc3² + 2 l1 l2 cos θ2 + 2 l2 lc3 cos θ3
+ 2 l1 lc3 cos(θ2+θ3))), so the m3 term is multiplied by m2 (= 2): counted twice. The published Table 4 needs it.
Only M11 changes; c and g are the textbook ones in both variants (the appendix's c and g are). The published
variant is not the inertia of any rigid body (c is not its Christoffel vector), so energy is not conserved with
it: use it to reproduce the table, never as a plant.

The Coriolis/centrifugal vector (Christoffel symbols of the textbook M; matches appendix F) with ω = q̇:

    c1 = −β12 sin θ2 (2ω1ω2 + ω2²) − β23 sin θ3 ((ω1+ω2+ω3)² − (ω1+ω2)²) − β13 sin(θ2+θ3) ((ω1+ω2+ω3)² − ω1²)
    c2 = (β12 sin θ2 + β13 sin(θ2+θ3)) ω1² − β23 sin θ3 ((ω1+ω2+ω3)² − (ω1+ω2)²)
    c3 = β23 sin θ3 (ω1+ω2)² + β13 sin(θ2+θ3) ω1²

and gravity g(q) = ∂U/∂q with U = g Σ m_i y_ci (eq 34).

Every function broadcasts over leading axes: q of shape (..., 3) gives results of shape (..., ...).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

MASS_MATRIX_VARIANTS = ("textbook", "published")


@dataclass(frozen=True)
class RrrParams:
    """Immutable parameters of the RRR arm (Table 2 of the source by default).

    lengths: link lengths l_i [m]; thickness: bar thickness b [m]; masses: m_i [kg]; g: gravity [m/s²] along −y;
    mass_matrix: "textbook" (the rigid-body inertia) or "published" (appendix F's M11, see the module docstring).
    """

    lengths: tuple[float, float, float] = (1.0, 1.0, 1.0)
    thickness: float = 0.10
    masses: tuple[float, float, float] = (5.0, 2.0, 1.0)
    g: float = 9.81
    mass_matrix: str = "textbook"

    def __post_init__(self):
        object.__setattr__(self, "lengths", tuple(float(v) for v in self.lengths))
        object.__setattr__(self, "masses", tuple(float(v) for v in self.masses))
        if len(self.lengths) != 3 or min(self.lengths) <= 0.0:
            raise ValueError(f"lengths must be three positive values, got {self.lengths}")
        if len(self.masses) != 3 or min(self.masses) <= 0.0:
            raise ValueError(f"masses must be three positive values, got {self.masses}")
        if self.thickness < 0.0:
            raise ValueError(f"thickness must be >= 0, got {self.thickness}")
        if self.mass_matrix not in MASS_MATRIX_VARIANTS:
            raise ValueError(f"mass_matrix must be one of {MASS_MATRIX_VARIANTS}, got {self.mass_matrix!r}")

    @property
    def com(self) -> tuple[float, float, float]:
        """Centre-of-mass distances lc_i = l_i / 2 from each joint [m]."""
        return tuple(0.5 * length for length in self.lengths)

    @property
    def inertias(self) -> tuple[float, float, float]:
        """Link inertias about their centres of mass, I_i = m_i (l_i² + b²) / 12 (eq 33) [kg m²]."""
        b2 = self.thickness ** 2
        return tuple(m * (length ** 2 + b2) / 12.0 for m, length in zip(self.masses, self.lengths))

    @property
    def wrist_range(self) -> tuple[float, float]:
        """Reachable distance of joint 3 (the wrist) from the base: [|l1 − l2|, l1 + l2] [m]."""
        l1, l2, _ = self.lengths
        return abs(l1 - l2), l1 + l2


DEFAULT_PARAMS = RrrParams()


def _absolute_angles(q):
    q = np.asarray(q, dtype=float)
    return np.cumsum(q, axis=-1)


def forward_kinematics(q, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """End-effector pose (x_e, y_e, α) for joint angles q (..., 3) → (..., 3) (eqs 7, 8)."""
    phi = _absolute_angles(q)
    lengths = np.asarray(params.lengths)
    x = np.sum(lengths * np.cos(phi), axis=-1)
    y = np.sum(lengths * np.sin(phi), axis=-1)
    return np.stack([x, y, phi[..., 2]], axis=-1)


def joint_positions(q, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Base, joint 2, joint 3 and end-effector positions (..., 4, 2), e.g. for drawing the arm."""
    phi = _absolute_angles(q)
    lengths = np.asarray(params.lengths)
    steps = np.stack([lengths * np.cos(phi), lengths * np.sin(phi)], axis=-1)
    points = np.cumsum(steps, axis=-2)
    base = np.zeros(points.shape[:-2] + (1, 2))
    return np.concatenate([base, points], axis=-2)


def task_jacobian(q, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """2×3 task Jacobian J(q) of (x_e, y_e) (eq 24) → (..., 2, 3).

    J[0, j] = −Σ_{i≥j} l_i sin φ_i,   J[1, j] = Σ_{i≥j} l_i cos φ_i.
    """
    phi = _absolute_angles(q)
    lengths = np.asarray(params.lengths)
    # Reverse cumulative sums: column j collects the links from j to the tip.
    sx = np.cumsum((lengths * np.sin(phi))[..., ::-1], axis=-1)[..., ::-1]
    cx = np.cumsum((lengths * np.cos(phi))[..., ::-1], axis=-1)[..., ::-1]
    return np.stack([-sx, cx], axis=-2)


def task_jacobian_dot(q, qd, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Time derivative J̇(q, q̇) of the task Jacobian → (..., 2, 3).

    With ω_i = dφ_i/dt:  J̇[0, j] = −Σ_{i≥j} l_i cos φ_i ω_i,   J̇[1, j] = −Σ_{i≥j} l_i sin φ_i ω_i.
    """
    phi = _absolute_angles(q)
    omega = _absolute_angles(qd)
    lengths = np.asarray(params.lengths)
    cw = np.cumsum((lengths * np.cos(phi) * omega)[..., ::-1], axis=-1)[..., ::-1]
    sw = np.cumsum((lengths * np.sin(phi) * omega)[..., ::-1], axis=-1)[..., ::-1]
    return np.stack([-cw, -sw], axis=-2)


def full_jacobian(q, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """3×3 Jacobian of (x_e, y_e, α) (eq 23): the task Jacobian plus the row (1, 1, 1) → (..., 3, 3)."""
    jac = task_jacobian(q, params)
    ones = np.ones(jac.shape[:-2] + (1, 3))
    return np.concatenate([jac, ones], axis=-2)


def full_jacobian_dot(q, qd, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Time derivative of the 3×3 Jacobian: J̇ of the task rows and a zero orientation row → (..., 3, 3)."""
    jac_dot = task_jacobian_dot(q, qd, params)
    zeros = np.zeros(jac_dot.shape[:-2] + (1, 3))
    return np.concatenate([jac_dot, zeros], axis=-2)


def orientation_range(x: float, y: float, params: RrrParams = DEFAULT_PARAMS) -> tuple[float, float]:
    """Interval [lo, hi] [rad] of end-effector orientations α reachable at position (x, y).

    The wrist w = p − l3 (cos α, sin α) must satisfy |w| ≤ l1 + l2, i.e. cos(α − φ) ≥
    (ρ² + l3² − (l1+l2)²) / (2 ρ l3) with ρ = |p|, φ = atan2(y, x). Returns (φ − δ, φ + δ); a full turn when every
    α is reachable. When l1 ≠ l2 a hole around α = φ (|w| < |l1 − l2|) may also be excluded; ``inverse_kinematics``
    checks both bounds. Raises ValueError when no orientation reaches (x, y).
    """
    r_min, r_max = params.wrist_range
    l3 = params.lengths[2]
    rho = math.hypot(x, y)
    phi = math.atan2(y, x)
    if rho < 1e-12:
        if r_min <= l3 <= r_max:
            return -math.pi, math.pi
        raise ValueError(f"position ({x}, {y}) is unreachable for any orientation")
    cos_min = (rho ** 2 + l3 ** 2 - r_max ** 2) / (2.0 * rho * l3)
    if cos_min > 1.0:
        raise ValueError(
            f"position ({x}, {y}) is unreachable: distance {rho:.4f} m exceeds the arm reach "
            f"{r_max + l3:.4f} m")
    if cos_min <= -1.0:
        return phi - math.pi, phi + math.pi
    half_width = math.acos(cos_min)
    return phi - half_width, phi + half_width


def _range_message(x, y, params) -> str:
    try:
        lo, hi = orientation_range(x, y, params)
    except ValueError as error:
        return str(error)
    return (f"at ({x:g}, {y:g}) the reachable orientations are alpha in "
            f"[{math.degrees(lo):.3f}, {math.degrees(hi):.3f}] deg")


def inverse_kinematics(x, y, alpha, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Joint angles for the end-effector pose (x, y, α) (eqs 10-18); broadcasts → (..., 3).

    Wrist (x2, y2) = (x − l3 cos α, y − l3 sin α); cos θ2 = (x2² + y2² − l1² − l2²) / (2 l1 l2);
    the elbow branch sin θ2 = +√(1 − cos² θ2) (θ2 ∈ [0, π], as the source); θ1 = atan2(y2, x2) −
    atan2(l2 sin θ2, l1 + l2 cos θ2); θ3 = α − θ1 − θ2. Raises ValueError, naming the reachable range, when
    the wrist is out of reach.
    """
    l1, l2, l3 = params.lengths
    x, y, alpha = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, alpha)))
    x2 = x - l3 * np.cos(alpha)
    y2 = y - l3 * np.sin(alpha)
    d2 = x2 ** 2 + y2 ** 2
    cos2 = (d2 - l1 ** 2 - l2 ** 2) / (2.0 * l1 * l2)
    # A tiny tolerance keeps the exact boundary (stretched arm) reachable despite rounding.
    bad = np.abs(cos2) > 1.0 + 1e-12
    if np.any(bad):
        index = np.argwhere(bad)[0] if bad.ndim else ()
        bx, by, ba = float(x[tuple(index)]), float(y[tuple(index)]), float(alpha[tuple(index)])
        r_min, r_max = params.wrist_range
        raise ValueError(
            f"pose (x={bx:g}, y={by:g}, alpha={math.degrees(ba):.3f} deg) is unreachable: wrist distance "
            f"{math.sqrt(d2[tuple(index)]):.4f} m is outside [{r_min:g}, {r_max:g}] m; "
            + _range_message(bx, by, params))
    cos2 = np.clip(cos2, -1.0, 1.0)
    sin2 = np.sqrt(1.0 - cos2 ** 2)
    theta2 = np.arctan2(sin2, cos2)
    theta1 = np.arctan2(y2, x2) - np.arctan2(l2 * sin2, l1 + l2 * cos2)
    theta1 = np.arctan2(np.sin(theta1), np.cos(theta1))  # same branch as the source's atan2(s1, c1)
    theta3 = alpha - theta1 - theta2
    return np.stack([theta1, theta2, theta3], axis=-1)


@lru_cache(maxsize=64)
def _inertia_constants(params: RrrParams):
    l1, l2, _ = params.lengths
    m1, m2, m3 = params.masses
    lc1, lc2, lc3 = params.com
    i1, i2, i3 = params.inertias
    beta12 = l1 * (m2 * lc2 + m3 * l2)
    beta23 = m3 * l2 * lc3
    beta13 = m3 * l1 * lc3
    m33 = i3 + m3 * lc3 ** 2
    m22_0 = i2 + i3 + m2 * lc2 ** 2 + m3 * (l2 ** 2 + lc3 ** 2)
    m11_0 = i1 + i2 + i3 + m1 * lc1 ** 2 + m2 * (l1 ** 2 + lc2 ** 2) + m3 * (l1 ** 2 + l2 ** 2 + lc3 ** 2)
    return beta12, beta23, beta13, m11_0, m22_0, m33


def mass_matrix(q, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Inertia matrix M(q) → (..., 3, 3); the variant follows ``params.mass_matrix`` (module docstring)."""
    q = np.asarray(q, dtype=float)
    beta12, beta23, beta13, m11_0, m22_0, m33 = _inertia_constants(params)
    c2 = np.cos(q[..., 1])
    c3 = np.cos(q[..., 2])
    c23 = np.cos(q[..., 1] + q[..., 2])
    m11 = m11_0 + 2.0 * beta12 * c2 + 2.0 * beta23 * c3 + 2.0 * beta13 * c23
    if params.mass_matrix == "published":
        # Appendix F: m2 * (... + m3 * |r_c3|²) adds (m2 − 1) more copies of m3 |r_c3|² to M11.
        l1, l2, _ = params.lengths
        m2, m3 = params.masses[1], params.masses[2]
        lc3 = params.com[2]
        r_c3_sq = l1 ** 2 + l2 ** 2 + lc3 ** 2 + 2 * l1 * l2 * c2 + 2 * l2 * lc3 * c3 + 2 * l1 * lc3 * c23
        m11 = m11 + (m2 - 1.0) * m3 * r_c3_sq
    m12 = m22_0 + beta12 * c2 + 2.0 * beta23 * c3 + beta13 * c23
    m13 = m33 + beta23 * c3 + beta13 * c23
    m22 = m22_0 + 2.0 * beta23 * c3
    m23 = m33 + beta23 * c3
    # Filling a preallocated array is several times faster than stacking (this runs in every rollout step).
    out = np.empty(c2.shape + (3, 3))
    out[..., 0, 0] = m11
    out[..., 0, 1] = out[..., 1, 0] = m12
    out[..., 0, 2] = out[..., 2, 0] = m13
    out[..., 1, 1] = m22
    out[..., 1, 2] = out[..., 2, 1] = m23
    out[..., 2, 2] = m33
    return out


def coriolis(q, qd, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Coriolis/centrifugal vector c(q, q̇) → (..., 3) (module docstring; textbook in both variants)."""
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    beta12, beta23, beta13, *_ = _inertia_constants(params)
    s2 = np.sin(q[..., 1])
    s3 = np.sin(q[..., 2])
    s23 = np.sin(q[..., 1] + q[..., 2])
    w1 = qd[..., 0]
    w12 = w1 + qd[..., 1]
    w123 = w12 + qd[..., 2]
    tip = w123 ** 2 - w12 ** 2  # (ω1+ω2+ω3)² − (ω1+ω2)²
    out = np.empty(np.broadcast_shapes(s2.shape, w1.shape) + (3,))
    out[..., 0] = -beta12 * s2 * (w12 ** 2 - w1 ** 2) - beta23 * s3 * tip - beta13 * s23 * (w123 ** 2 - w1 ** 2)
    out[..., 1] = (beta12 * s2 + beta13 * s23) * w1 ** 2 - beta23 * s3 * tip
    out[..., 2] = beta23 * s3 * w12 ** 2 + beta13 * s23 * w1 ** 2
    return out


def gravity(q, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Gravity vector g(q) = ∂U/∂q → (..., 3), gravity along −y."""
    phi = _absolute_angles(q)
    l1, l2, _ = params.lengths
    m1, m2, m3 = params.masses
    lc1, lc2, lc3 = params.com
    weights = params.g * np.array([m1 * lc1 + (m2 + m3) * l1, m2 * lc2 + m3 * l2, m3 * lc3])
    # g_j = Σ_{i≥j} w_i cos φ_i: link i's weight acts on every joint before it.
    return np.cumsum((weights * np.cos(phi))[..., ::-1], axis=-1)[..., ::-1]


def inverse_dynamics(q, qd, qdd, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Joint torques τ = M(q) q̈ + c(q, q̇) + g(q) (eq 35) → (..., 3)."""
    qdd = np.asarray(qdd, dtype=float)
    inertia = mass_matrix(q, params)
    return np.einsum("...ij,...j->...i", inertia, qdd) + coriolis(q, qd, params) + gravity(q, params)


def forward_dynamics(q, qd, tau, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """Joint accelerations q̈ = M(q)⁻¹ (τ − c(q, q̇) − g(q)) → (..., 3)."""
    rhs = np.asarray(tau, dtype=float) - coriolis(q, qd, params) - gravity(q, params)
    return np.linalg.solve(mass_matrix(q, params), rhs[..., None])[..., 0]


def kinetic_energy(q, qd, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """K = ½ q̇ᵀ M(q) q̇ [J]."""
    qd = np.asarray(qd, dtype=float)
    return 0.5 * np.einsum("...i,...ij,...j->...", qd, mass_matrix(q, params), qd)


def potential_energy(q, params: RrrParams = DEFAULT_PARAMS) -> np.ndarray:
    """U = g Σ m_i y_ci (eq 34) [J], zero at the base height."""
    phi = _absolute_angles(q)
    lengths = np.asarray(params.lengths)
    com = np.asarray(params.com)
    sines = np.sin(phi)
    joint_heights = np.cumsum(lengths * sines, axis=-1) - lengths * sines  # height of joint i
    y_com = joint_heights + com * sines
    return params.g * np.sum(np.asarray(params.masses) * y_com, axis=-1)


class RrrPlant:
    """The RRR arm as a plant for the simulator: state x = (q, q̇) ∈ R⁶, input τ ∈ R³ [N m].

    ``step`` holds τ constant over dt and integrates ẋ = (q̇, M⁻¹(τ − c − g − B q̇)) with classical RK4 on
    n = ceil(dt / max_substep) equal sub-steps (default max_substep = 0.25 ms, i.e. 4 sub-steps per 1 ms). The
    rigid dynamics have no springs, so plain RK4 is enough: in free swing (τ = 0, E ≈ 21 J) the energy drifted
    2.4e-10 J in 2 s with the default and 6e-8 J with one sub-step per ms (test_model.py bounds
    it at 1e-8 J over 0.5 s). ``friction`` is an optional viscous coefficient per joint (B, N m s/rad), zero by
    default. The model object is immutable; the state lives with the caller.
    """

    joint_names = ("joint1", "joint2", "joint3")
    n_inputs = 3

    def __init__(self, params: RrrParams = DEFAULT_PARAMS, *, friction=(0.0, 0.0, 0.0),
                 max_substep: float = 2.5e-4):
        if max_substep <= 0.0:
            raise ValueError(f"max_substep must be > 0, got {max_substep}")
        friction = np.asarray(friction, dtype=float)
        if friction.shape != (3,) or np.any(friction < 0.0):
            raise ValueError(f"friction must be three values >= 0, got {friction}")
        self.params = params
        self.friction = friction
        self.max_substep = float(max_substep)

    def initial_state(self, q0, qd0=(0.0, 0.0, 0.0)) -> np.ndarray:
        """State vector (q0, q̇0) → (6,)."""
        q0 = np.asarray(q0, dtype=float).reshape(3)
        qd0 = np.asarray(qd0, dtype=float).reshape(3)
        return np.concatenate([q0, qd0])

    def derivative(self, x, tau) -> np.ndarray:
        """ẋ = (q̇, q̈) with q̈ = M⁻¹(τ − c − g − B q̇)."""
        x = np.asarray(x, dtype=float)
        q, qd = x[..., :3], x[..., 3:]
        tau_net = np.asarray(tau, dtype=float) - self.friction * qd
        return np.concatenate([qd, forward_dynamics(q, qd, tau_net, self.params)], axis=-1)

    def step(self, x, tau, dt: float) -> np.ndarray:
        """State after dt with τ held (RK4 on ceil(dt / max_substep) sub-steps)."""
        if dt < 0.0:
            raise ValueError(f"dt must be >= 0, got {dt}")
        x = np.asarray(x, dtype=float)
        if dt == 0.0:
            return x.copy()
        n_sub = max(1, math.ceil(dt / self.max_substep - 1e-9))
        h = dt / n_sub
        tau = np.asarray(tau, dtype=float)
        for _ in range(n_sub):
            k1 = self.derivative(x, tau)
            k2 = self.derivative(x + 0.5 * h * k1, tau)
            k3 = self.derivative(x + 0.5 * h * k2, tau)
            k4 = self.derivative(x + h * k3, tau)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def energy(self, x) -> float:
        """Total mechanical energy K + U of state x [J] (meaningful with the textbook inertia)."""
        x = np.asarray(x, dtype=float)
        return kinetic_energy(x[..., :3], x[..., 3:], self.params) + potential_energy(x[..., :3], self.params)
