"""LQR per joint of the rpp paper (docs/rpp.md): u = −k x on the printed state-space models of section 3.2.

    J = ∫ (xᵀ Q x + R u²) dt,   k = R⁻¹ Bᵀ P,   Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0

``lqr_gain`` solves it with python-control's ``control.lqr``. With the printed weights it gives the published k of
joint 3 but not of joints 1 and 2 (it gives 10× the published position gain and different other entries).

Which weights the source used for joints 1 and 2: in both models the first column of A is zero (the position
feeds nothing back), so the (1, 1) entry of the Riccati equation reduces to (PB)₁² / R = Q₁₁ and

    k₁ = ±√(Q₁₁ / R)        exactly, whatever the rest of A, B, Q.

The published position gains then give R/Q₁₁ = 1/k₁²: 1/0.0100² = 10 000 for joint 1 and 1/0.0141² ≈ 5 030
= 10 060/2 for joint 2 (Q₁₁ = 2; 0.0141 is printed to 3 digits, √(2/10⁴) = 0.01414). Both say R = 10⁴ = 100²
with the printed Q, i.e. 100 times the printed R = 100 (the same k as Q/100 with R = 100: k depends on Q/R only).
Nothing is fitted: R follows from one published entry and the remaining entries (three for joint 1, one for
joint 2) are the check — they match within 0.05 %. Joint 2's k₁ comes out −0.014142, printed −0.0141: 0.3 % off,
which is the rounding to four decimals (every other gain also equals the computed one rounded to four decimals,
joint 1's last digits only with A[3, 2] = 5/3 instead of the printed 1.667). ``reproducing_weights`` returns
these weights; the design keeps the printed A.

Tracking a step reference r (the source's "step of 10"): the equilibrium (x_r, u_r) with A x_r + B u_r = 0 and
position x_r[0] = r, and u = u_r − k (x − x_r) (``LqrTracker``). This is the same law as u = N̄ r − k x with the
usual precompensator N̄, and leaves the regulator's dynamics unchanged.
"""
from __future__ import annotations

import numpy as np

from arm_rpp.model import JOINT_NAMES, joint_matrices

# Section 3.2: the published gains, u = −k x.
PUBLISHED_GAINS = {
    "joint1": (-0.0100, -0.0001, -1.3334, -1.0329),
    "joint2": (-0.0141, -0.0368),
    "joint3": (-8.6145, -12.4583, -18.4413, -28.5162),
}

# Section 3.2: the weights as printed, (Q, R).
PRINTED_WEIGHTS = {
    "joint1": (np.eye(4), 100.0),
    "joint2": (np.array([[2.0, 2.0], [2.0, 2.0]]), 100.0),
    "joint3": (np.eye(4), 10.0),
}

# R actually behind the published gains (module docstring): 100² for joints 1 and 2, as printed for joint 3.
REPRODUCING_CONTROL_WEIGHTS = {"joint1": 100.0 ** 2, "joint2": 100.0 ** 2, "joint3": 10.0}


def _check_joint(joint: str) -> None:
    if joint not in JOINT_NAMES:
        raise ValueError(f"joint must be one of {JOINT_NAMES}, got {joint!r}")


def printed_weights(joint: str) -> tuple[np.ndarray, float]:
    """(Q, R) as printed in section 3.2."""
    _check_joint(joint)
    q, r = PRINTED_WEIGHTS[joint]
    return q.copy(), r


def reproducing_weights(joint: str) -> tuple[np.ndarray, float]:
    """(Q, R) that give the published k: the printed Q with R = 10⁴ for joints 1 and 2 (see module docstring)."""
    _check_joint(joint)
    return PRINTED_WEIGHTS[joint][0].copy(), REPRODUCING_CONTROL_WEIGHTS[joint]


def implied_control_weight(q11: float, k1: float) -> float:
    """R from a position gain when A's first column is zero: k₁² = Q₁₁/R ⇒ R = Q₁₁/k₁²."""
    if k1 == 0.0:
        raise ValueError("k1 = 0 implies no finite R")
    return q11 / k1 ** 2


def lqr_gain(joint: str, q: np.ndarray, r: float) -> np.ndarray:
    """k (1-D) of u = −k x from ``control.lqr`` on the printed A, B of `joint`."""
    import control  # design-time dependency only: the published gains need no python-control

    _check_joint(joint)
    a, b = joint_matrices("printed_state_space", joint)
    k, _, _ = control.lqr(a, b.reshape(-1, 1), np.asarray(q, dtype=float), np.atleast_2d(float(r)))
    return np.asarray(k, dtype=float).reshape(-1)


def relative_gain_error(k, published) -> np.ndarray:
    """|k − k_pub| / |k_pub| entry by entry."""
    k, published = np.asarray(k, dtype=float), np.asarray(published, dtype=float)
    return np.abs(k - published) / np.abs(published)


def equilibrium(a: np.ndarray, b: np.ndarray, position: float) -> tuple[np.ndarray, float]:
    """(x_r, u_r) with A x_r + B u_r = 0 and x_r[0] = position (raises if the plant has a zero at s = 0)."""
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n], m[:n, n], m[n, 0] = a, b, 1.0
    rhs = np.zeros(n + 1)
    rhs[n] = position
    sol = np.linalg.solve(m, rhs)
    return sol[:n], float(sol[n])


class LqrTracker:
    """u = u_r − k (x − x_r), with (x_r, u_r) the equilibrium at the reference position (module docstring)."""

    def __init__(self, k, a: np.ndarray, b: np.ndarray):
        self.k = np.asarray(k, dtype=float).reshape(-1)
        self.a, self.b = np.asarray(a, dtype=float), np.asarray(b, dtype=float).reshape(-1)
        if self.k.shape != self.b.shape or self.a.shape != (self.b.size, self.b.size):
            raise ValueError(f"k {self.k.shape}, A {self.a.shape}, B {self.b.shape} do not match")
        self._unit_x, self._unit_u = equilibrium(self.a, self.b, 1.0)  # linear in the reference

    def command(self, reference: float, x: np.ndarray) -> float:
        """Control for the state x of this joint and the reference position."""
        x_r, u_r = reference * self._unit_x, reference * self._unit_u
        return float(u_r - self.k @ (np.asarray(x, dtype=float) - x_r))

    def closed_loop_poles(self) -> np.ndarray:
        """Eigenvalues of A − B k."""
        return np.linalg.eigvals(self.a - np.outer(self.b, self.k))


# Which k a run uses: the published one, or control.lqr's with the reproducing or the printed weights.
GAIN_SETS = ("published", "reproducing_weights", "printed_weights")


def gain_set(joint: str, which: str = "published") -> np.ndarray:
    """k (1-D) of `joint` from the gain set `which` (one of ``GAIN_SETS``)."""
    _check_joint(joint)
    if which == "published":
        return np.array(PUBLISHED_GAINS[joint], dtype=float)
    if which == "reproducing_weights":
        return lqr_gain(joint, *reproducing_weights(joint))
    if which == "printed_weights":
        return lqr_gain(joint, *printed_weights(joint))
    raise ValueError(f"gain set must be one of {GAIN_SETS}, got {which!r}")


def tracker(joint: str, which: str = "published") -> LqrTracker:
    """The source's LQR on its own design model (the printed A, B of `joint`) with the gain set `which`."""
    a, b = joint_matrices("printed_state_space", joint)
    return LqrTracker(gain_set(joint, which), a, b)


def published_tracker(joint: str) -> LqrTracker:
    """The source's LQR on its own design model (the printed A, B of `joint`) with the published k."""
    return tracker(joint, "published")
