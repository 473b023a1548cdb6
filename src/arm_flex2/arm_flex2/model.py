"""flex2: a 2-DOF arm with flexible joints driven by DC motors (the dissertation's section 2.5).

State x = (θ1, θ̇1, θ2, θ̇2, θM1, θ̇M1, θM2, θ̇M2): link angles (θ2 relative to link 1) and motor angles.
Input U = (U1, U2): motor currents [A].

    links  (eq 2.44/2.48):  θ̈  = P(θ) (τs − k_a θ̇ − h(θ, θ̇) − G(θ))
    spring (eq 2.46):       τs = b_s (θ̇M − θ̇) + k_s (θM − θ)
    motors (eq 2.47):       J θ̈M = k_t U − b_v θ̇M − τs

with M(θ) of eq 2.43 (point masses at the link ends), h the standard Coriolis/centrifugal vector and
G = ∂V/∂θ of the potential of eq 2.40, V = m1 g L1 cos θ1 + m2 g (L1 cos θ1 + L2 cos(θ1+θ2)).

Two variants (see docs/flex2-model.md for every deviation from the printed text and why):

- ``physical``: P = M⁻¹ and the motor row as physics writes it (+k_s θ coupling in τs).
- ``published``: the text as printed where the published tables need it — P with the printed signs
  (p11 = −m22/d, p12 = −m21/d, p21 = −m12/d, p22 = −m11/d) and the motor row of eqs 2.48/2.49 with −k_s x1
  (resp. −k_s x3), i.e. the motor sees k_s(θM + θ) instead of k_s(θM − θ).

ẋ = f(x, U) itself is written once, on scalars, in `equations.rates`: CPython runs it here and the simulator
runs it compiled.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace
from functools import lru_cache

import numpy as np

from arm_flex2 import equations

JOINT_NAMES = ("link1", "link2", "motor1", "motor2")  # position = x[0::2], velocity = x[1::2]
MOTOR_NAMES = ("motor1", "motor2")
VARIANTS = ("published", "physical")
JACOBIAN_EPS = 1e-7   # the central differences' relative step


@dataclass(frozen=True)
class Flex2Params:
    """Table 2 of the source; SI units. Immutable: a run never changes its model."""
    m1: float = 1.0        # kg, point mass at the end of link 1
    m2: float = 1.0        # kg
    L1: float = 0.8        # m
    L2: float = 0.8        # m
    g: float = 9.8         # m/s²
    k_t: float = 0.8       # N·m/A, motor torque constant
    k_s: float = 450.0     # N·m/rad, joint stiffness
    b_s: float = 510.0     # N·m·s/rad, joint damping
    k_a: float = 6.0       # N·m·s/rad, link viscous friction
    b_v: float = 0.02      # N·m·s/rad, motor viscous friction
    J: float = 0.0002      # kg·m², motor inertia
    variant: str = "published"

    def __post_init__(self):
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {self.variant!r}")
        for name in ("m1", "m2", "L1", "L2", "k_t", "J"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")

    def with_(self, **changes) -> "Flex2Params":
        return replace(self, **changes)

    @classmethod
    def from_config(cls, config: dict) -> "Flex2Params":
        """The model from a node's validated parameters (other keys are ignored)."""
        return cls(**{f.name: config[f.name] for f in fields(cls) if f.name in config})


def _mass_entries(p: Flex2Params, theta2: float) -> tuple[float, float, float]:
    """(m11, m12, m22) of eq 2.43 as Python floats: the feedforward evaluates them at every step, and numpy
    scalars cost several times as much per operation (numpy's cos, and the same doubles)."""
    c2 = float(np.cos(theta2))
    m22 = p.m2 * p.L2 ** 2
    m12 = m22 + p.m2 * p.L1 * p.L2 * c2
    m11 = (p.m1 + p.m2) * p.L1 ** 2 + m22 + 2 * p.m2 * p.L1 * p.L2 * c2
    return m11, m12, m22


def mass_matrix(p: Flex2Params, theta2: float) -> np.ndarray:
    """Eq 2.43, relative θ2."""
    m11, m12, m22 = _mass_entries(p, theta2)
    return np.array([[m11, m12], [m12, m22]])


def link_inverse_inertia(p: Flex2Params, theta2: float) -> np.ndarray:
    """P of eq 2.44: the true M⁻¹ (physical) or the printed-sign matrix (published, eq 2.48)."""
    m11, m12, m22 = _mass_entries(p, theta2)
    d = m11 * m22 - m12 * m12
    if p.variant == "published":
        return -np.array([[m22, m12], [m12, m11]]) / d
    return np.array([[m22, -m12], [-m12, m11]]) / d


def gravity(p: Flex2Params, theta1: float, theta2: float) -> np.ndarray:
    """G = ∂V/∂θ for V of eq 2.40 (the g1 of eq 2.45; g2 = −m2 g L2 sin(θ1+θ2), the printed g2 copies c2)."""
    s12 = float(np.sin(theta1 + theta2))
    g2 = -p.m2 * p.g * p.L2 * s12
    g1 = -(p.m1 + p.m2) * p.g * p.L1 * float(np.sin(theta1)) + g2
    return np.array([g1, g2])


def input_matrix(p: Flex2Params) -> np.ndarray:
    """B: currents act on the motor accelerations only."""
    B = np.zeros((8, 2))
    B[5, 0] = B[7, 1] = p.k_t / p.J
    return B


def derivative(p: Flex2Params, x: np.ndarray, U: np.ndarray) -> np.ndarray:
    """ẋ = f(x, U) of the chosen variant (eq 2.49 for ``published``)."""
    return derivative_function(p)(x, U)


@lru_cache(maxsize=64)
def derivative_function(p: Flex2Params):
    """`derivative(p, ·, ·)` as a function of (x, U) alone, with the products of parameters taken once.

    `equations.rates` on Python floats: it runs at every sub-step of every step, where numpy's per-call
    overhead on 2-vectors would dominate (the simulator's unlimited laws run its compiled form instead).
    """
    c = equations.constants(p).tolist()
    rates = equations.rates

    def f(x: np.ndarray, U: np.ndarray) -> np.ndarray:
        return rates(c, x.tolist(), np.asarray(U, dtype=float).tolist())

    return f


def jacobian(p: Flex2Params, x: np.ndarray, eps: float = JACOBIAN_EPS) -> np.ndarray:
    """∂f/∂x at (x, U = 0) by central differences (f is affine in U, so B is exact apart).

    Column j is (f(x + δ_j e_j) − f(x − δ_j e_j)) / (2 δ_j), δ_j = eps·max(1, |x_j|); the 16 shifted states are
    built as two arrays at once. The simulator runs the same scheme compiled (`equations.jacobian`).
    """
    f = derivative_function(p)
    U0 = np.zeros(2)
    x = np.asarray(x, dtype=float)
    delta = eps * np.maximum(1.0, np.abs(x))
    shifts = np.diag(delta)
    forward = np.array([f(row, U0) for row in x + shifts])
    backward = np.array([f(row, U0) for row in x - shifts])
    return ((forward - backward) / (2 * delta)[:, None]).T.copy()


def equilibrium_current(p: Flex2Params, x: np.ndarray) -> np.ndarray:
    """The current that holds a static state x (zero velocities): k_t U = motor spring torque."""
    link_sign = -1.0 if p.variant == "published" else 1.0
    th, thM = x[[0, 2]], x[[4, 6]]
    return p.k_s * (thM - link_sign * th) / p.k_t
