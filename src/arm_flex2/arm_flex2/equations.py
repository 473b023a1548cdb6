"""flex2's equations of motion on scalars, and the simulator's loop that evaluates them most often, written in
the part of Python that numba compiles. This module imports no numba: CPython runs `rates` for every caller of
`model.derivative_function`, and `arm_flex2.kernel` compiles `rates`, `jacobian` and `substeps` for the
simulator.

They share this one file because numba's cache is invalidated only by a change to the file of the function it
compiled: a compiled loop in another file would keep the old equations after they change here.
"""
from __future__ import annotations

import math

import numpy as np


def constants(p) -> np.ndarray:
    """The products of a model's parameters that `rates` reads, each the same left-to-right product the
    equation computes (so the result is the same double as evaluating the equation in full). An array, not a
    model: one compilation of `rates` serves every parameter set and both variants."""
    m22 = p.m2 * p.L2 * p.L2
    published = p.variant == "published"
    return np.array([
        m22,
        p.m2 * p.L1 * p.L2,                       # m2 L1 L2
        (p.m1 + p.m2) * p.L1 * p.L1 + m22,        # m11 = this + 2 m2 L1 L2 cos θ2
        2.0 * p.m2 * p.L1 * p.L2,
        -p.m2 * p.g * p.L2,                       # G2 = this · sin(θ1 + θ2)
        -(p.m1 + p.m2) * p.g * p.L1,              # G1 = this · sin θ1 + G2
        # P's diagonal: the printed P negates it (p11 = −m22/d, p22 = −m11/d), the true M⁻¹ does not.
        -1.0 if published else 1.0,
        # The printed motor row reads −k_s x1: the spring term on the motor is k_s(θM + θ), not k_s(θM − θ).
        -1.0 if published else 1.0,
        p.b_s, p.k_s, p.k_a, p.k_t, p.b_v, p.J,
    ])


def rates(c, x, U):
    """ẋ = f(x, U) for the constants c = `constants(p)` (sequences of floats or arrays)."""
    m22, m2L1L2, m11_const, m11_cos, g2_sin, g1_sin, diagonal_sign, link_sign, b_s, k_s, k_a, k_t, b_v, J = c
    th1, dth1, th2, dth2, thM1, dthM1, thM2, dthM2 = x
    U1, U2 = U
    # Mass matrix (eq 2.43) and P.
    c2, s2 = math.cos(th2), math.sin(th2)
    m12 = m22 + m2L1L2 * c2
    m11 = m11_const + m11_cos * c2
    d = m11 * m22 - m12 * m12
    p11, p12, p21, p22 = diagonal_sign * m22 / d, -m12 / d, -m12 / d, diagonal_sign * m11 / d
    # Spring, friction, Coriolis (h) and gravity (G = ∂V/∂θ, eq 2.40).
    ts1 = b_s * (dthM1 - dth1) + k_s * (thM1 - th1)
    ts2 = b_s * (dthM2 - dth2) + k_s * (thM2 - th2)
    a = m2L1L2 * s2
    h1, h2 = -a * (2.0 * dth1 * dth2 + dth2 * dth2), a * dth1 * dth1
    G2 = g2_sin * math.sin(th1 + th2)
    G1 = g1_sin * math.sin(th1) + G2
    r1 = ts1 - k_a * dth1 - h1 - G1
    r2 = ts2 - k_a * dth2 - h2 - G2
    ms1 = b_s * (dthM1 - dth1) + k_s * (thM1 - link_sign * th1)
    ms2 = b_s * (dthM2 - dth2) + k_s * (thM2 - link_sign * th2)
    return np.array([dth1, p11 * r1 + p12 * r2, dth2, p21 * r1 + p22 * r2,
                     dthM1, (k_t * U1 - b_v * dthM1 - ms1) / J,
                     dthM2, (k_t * U2 - b_v * dthM2 - ms2) / J])


def jacobian(c, x, eps):
    """∂f/∂x at (x, U = 0) by central differences, as `model.jacobian` computes it (the same doubles): column j
    is (f(x + δ_j e_j) − f(x − δ_j e_j)) / (2 δ_j), δ_j = eps·max(1, |x_j|)."""
    n = x.shape[0]
    A = np.empty((n, n))
    U0 = np.zeros(2)
    for j in range(n):
        size = abs(x[j])
        delta = eps * (1.0 if size <= 1.0 else size)     # np.maximum's: a NaN stays NaN
        forward = x + 0.0          # as x + diag(δ) adds 0.0 off the diagonal (−0.0 becomes +0.0)
        forward[j] = x[j] + delta
        backward = x.copy()        # x − 0.0 is x
        backward[j] = x[j] - delta
        A[:, j] = (rates(c, forward, U0) - rates(c, backward, U0)) / (2 * delta)
    return A


def substeps(c, z, j, taus, h, phi1, ramp, point, tolerance, current, gain, reference, rate):
    """Sub-steps j, j+1, … of `ExponentialStepper.step` (at the times taus into the step) for an unlimited law,
    on z in place and in the stepper's order of operations: returns the first sub-step at which z has drifted
    from the Jacobian's operating point (the stepper refreshes φ1 and the ramp there and calls again), or
    len(taus).

    zoh: gain, reference and rate are None (U = current); policy: U = current + gain (reference + rate τ − z).
    ramp: h² φ2 ∂F/∂τ, None where the reference does not ramp.
    """
    while j < taus.shape[0]:
        # |z − point|∞ > tolerance, as ExponentialStepper._drifted: a NaN never counts as drift (its max is NaN).
        drifted = False
        for i in range(z.shape[0]):
            d = abs(z[i] - point[i])
            if d != d:
                drifted = False
                break
            drifted = drifted or d > tolerance
        if drifted:
            return j
        if gain is None:
            U = current
        else:
            U = current + gain @ (reference + rate * taus[j] - z)
        z[:] = z + h * (phi1 @ rates(c, z, U))
        if ramp is not None:
            z[:] = z + ramp
        j += 1
    return j
