"""Gain design for flex2: LQR on a linearisation (eqs 2.51–2.53), dlqr on its zero-order-hold model, and the
published gains of chapter 3.

Convention: with e = x̃ − x, the feedback current is u = K·e (python-control's u = −K(x − x̃)).
"""
from __future__ import annotations

import math

import numpy as np

from arm_flex2 import model as fm

# Chapter 3 of the dissertation (K) and its integral gains on (e1, e3, e5, e7).
PUBLISHED_K = np.array([
    [-708316.20, -5234.94, 989.1866, 1928.63, -705899.35, 74.669, -1086.83, 0.1509],
    [1036.8334, 1928.90, -707146.83, -3008.18, -989.18, 0.1509, -707630.34, 74.8439]])
PUBLISHED_KI = np.array([
    [2179449.33, 224821.58, 2280104.28, 21848.79],
    [162457.09, 2950790.59, 170105.19, 300778.54]])
# Q as the published K needs it: the text prints 1e9 as the last entry, 1e2 is what reproduces K.
PUBLISHED_Q = np.diag([1e9, 1e2, 1e9, 1e2, 1e9, 1e2, 1e9, 1e2])
PUBLISHED_R = 1e-3 * np.eye(2)
POINT_OPERATING_STATE = np.array([math.pi / 3, 0, math.pi / 2, 0, math.pi / 3, 0, math.pi / 2, 0])
INTEGRATED_STATES = (0, 2, 4, 6)   # e1, e3, e5, e7


def chapter3_state_matrix(p: fm.Flex2Params, theta1: float = math.pi / 3, theta2: float = math.pi / 2):
    """The A matrix of chapter 3 as the published K was computed from it (reconstructed: docs/flex2-model.md, "Gains").

    Printed-sign P of the absolute-angle (double pendulum) mass matrix at θ = (π/3, π/2), no gravity or
    Coriolis Jacobian, and motor rows whose k_s entries are missing except the x7 entry of row 8.
    With PUBLISHED_Q/R, `control.lqr` on it gives PUBLISHED_K within 0.05 % on 15 of 16 entries; the 16th,
    K[0,6] = −1036.87, mirrors K[1,0] = 1036.83: the printed −1086.83 is most likely a typo.
    """
    m11 = (p.m1 + p.m2) * p.L1 ** 2
    m12 = p.m2 * p.L1 * p.L2 * math.cos(theta1 - theta2)
    m22 = p.m2 * p.L2 ** 2
    d = m11 * m22 - m12 * m12
    p11, p12, p21, p22 = -m22 / d, -m12 / d, -m12 / d, -m11 / d
    ks, bs, ka, J, bv = p.k_s, p.b_s, p.k_a, p.J, p.b_v
    A = np.zeros((8, 8))
    A[0, 1] = A[2, 3] = A[4, 5] = A[6, 7] = 1.0
    A[1] = [-ks * p11, -p11 * (ka + bs), -ks * p12, -p12 * (ka + bs), ks * p11, bs * p11, ks * p12, bs * p12]
    A[3] = [-ks * p21, -p21 * (ka + bs), -ks * p22, -p22 * (ka + bs), ks * p21, bs * p21, ks * p22, bs * p22]
    A[5] = [0, bs / J, 0, 0, 0, -(bs + bv) / J, 0, 0]
    A[7] = [0, 0, 0, bs / J, 0, 0, -ks / J, -(bs + bv) / J]
    return A


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """K = R⁻¹BᵀP with P the stabilising solution of AᵀP + PA − PBR⁻¹BᵀP + Q = 0 (eq 2.51/2.52)."""
    import control   # here, not at the top: it costs ~2.5 s of CPU (matplotlib), which the published K never needs
    K, _, _ = control.lqr(A, B, Q, R)
    return np.asarray(K)


def zoh_model(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation (Ad, Bd) of ẋ = Ax + Bu."""
    from scipy.linalg import expm   # here: a run with published gains never loads scipy (a quarter second)
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    E = expm(block * Ts)
    return E[:n, :n], E[:n, n:]


def dlqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, Ts: float) -> np.ndarray:
    """Discrete LQR on the zero-order-hold model: the gain of a plain sampled loop at period Ts."""
    Ad, Bd = zoh_model(A, B, Ts)
    import control
    K, _, _ = control.dlqr(Ad, Bd, Q, R)
    return np.asarray(K)


def orient_gain(K: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """K or −K, whichever makes A − BK stable (u = K·e). The published K stabilises the `published`
    variant as printed and the `physical` variant with the opposite sign (its motor row has the other sign)."""
    for candidate in (K, -K):
        if np.linalg.eigvals(A - B @ candidate).real.max() < 0:
            return candidate
    raise ValueError("neither K nor −K stabilises the linearisation at the operating point")


def operating_linearisation(params: fm.Flex2Params, state: np.ndarray = POINT_OPERATING_STATE):
    """(A, B) of the variant at the operating state: what gains are designed and oriented on."""
    return fm.jacobian(params, state), fm.input_matrix(params)


def design(params: fm.Flex2Params, gains: str, Ts: float = 1e-3, Q=None, R=None,
           operating_state: np.ndarray = POINT_OPERATING_STATE) -> dict:
    """The feedback gain of a run and how it was obtained (recorded with every run).

    gains: ``published`` (chapter 3's K, oriented to the variant), ``lqr`` (continuous LQR on the variant's
    linearisation at the operating state), ``dlqr`` (discrete LQR on its zero-order-hold model at Ts).
    """
    A, B = operating_linearisation(params, operating_state)
    if gains == "published":
        K = orient_gain(PUBLISHED_K, A, B)
        Q = R = None
    elif gains == "lqr":
        Q = PUBLISHED_Q if Q is None else np.asarray(Q)
        R = PUBLISHED_R if R is None else np.asarray(R)
        K = lqr_gain(A, B, Q, R)
    elif gains == "dlqr":
        Q = DLQR_Q if Q is None else np.asarray(Q)
        R = DLQR_R if R is None else np.asarray(R)
        K = dlqr_gain(A, B, Q, R, Ts)
    else:
        raise ValueError(f"gains must be published, lqr or dlqr, got {gains!r}")
    return {"K": K, "gains": gains, "Q": None if Q is None else np.diag(Q).tolist(),
            "R": None if R is None else np.diag(R).tolist(), "Ts": Ts,
            "operating_state": operating_state.tolist()}


def integral_gain(K: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """The published K_i, oriented like `orient_gain`: ±K_i, whichever leaves the augmented loop
    ẋ = Ax + B(Ke + K_i z), ż = (e1, e3, e5, e7) without unstable poles.

    rank K_i = 2 for four integrated errors, so two integrator poles sit at 0 whatever the sign: only
    K_i·z is driven to rest, not each error (docs/flex2-model.md). For the published variant the stable
    orientation is −K_i (u = K e − K_i ∫e); the sign the text prints destabilises it (poles at +2.2, +3.2).
    """
    n = A.shape[0]
    C = np.zeros((len(INTEGRATED_STATES), n))
    C[range(len(INTEGRATED_STATES)), INTEGRATED_STATES] = 1.0
    best = None
    for candidate in (-PUBLISHED_KI, PUBLISHED_KI):
        aug = np.block([[A - B @ K, B @ candidate], [-C, np.zeros((len(INTEGRATED_STATES),) * 2)]])
        worst = np.linalg.eigvals(aug).real.max()
        if best is None or worst < best[0]:
            best = (worst, candidate)
    if best[0] > 1e-6:
        raise ValueError(f"neither sign of the published K_i keeps the loop stable (max Re λ = {best[0]:.3g})")
    return best[1]


# A sampled design for `zoh` at practical periods: weights chosen so the currents stay physical
# (tens of amperes at start, the gravity current at rest) instead of the published "cheap control".
DLQR_Q = np.diag([1e4, 1e0, 1e4, 1e0, 1e2, 1e-2, 1e2, 1e-2])
DLQR_R = np.diag([1.0, 1.0])
