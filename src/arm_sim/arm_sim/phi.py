"""φ1(A) = A⁻¹(e^A − I) and φ2(A) = A⁻²(e^A − I − A) of a small square matrix, by scaling and squaring, in
the Python that numba compiles (`arm_sim.stiff_step` refreshes them whenever the operating point moves).

A is scaled by 2⁻ˢ to a 1-norm of at most 1/2, where the Taylor series of φ2 truncated after the degree
DEGREE term is exact to 10⁻¹⁷ relative (the remainder is at most 2⁻¹⁵/15! of the first term); φ1 = I + Aφ2
and e^A = I + Aφ1 follow without a series of their own. Each doubling then uses

    e^{2A} = (e^A)²,   φ1(2A) = ½ φ1(A)(e^A + I),   φ2(2A) = ¼ (φ1(A)² + 2 φ2(A))

(the three commute: they are functions of A). On flex2's 8×8 closed loop this costs 20 µs against 149 µs for
scipy's expm of the 24×24 block matrix that holds the same φ1 and φ2, and agrees with it to the rounding of
the squarings (its tests: src/arm_sim/test/test_phi.py).
"""
import math

import numpy as np

DEGREE = 14             # of φ2's Taylor polynomial
SCALED_NORM = 0.5       # the scaled matrix's 1-norm at most
_INVERSE_FACTORIAL = np.array([1.0 / math.factorial(k) for k in range(DEGREE + 3)])


def product(a, b):
    n = a.shape[0]
    out = np.zeros((n, n))
    for i in range(n):
        for k in range(n):
            aik = a[i, k]
            if aik != 0.0:
                for j in range(n):
                    out[i, j] += aik * b[k, j]
    return out


def balancing(A):
    """Powers of two d with D⁻¹AD (D = diag(d)) of rows and columns of like size (Parlett and Reinsch, as
    LAPACK's dgebal): a state in rad beside one in rad/s makes ‖A‖ far larger than its spectrum, and every
    power of two off the norm is one squaring less. A power-of-two scaling is exact."""
    n = A.shape[0]
    d = np.ones(n)
    B = A.copy()
    converged = False
    while not converged:
        converged = True
        for i in range(n):
            c = 0.0
            r = 0.0
            for k in range(n):
                if k != i:
                    c += abs(B[k, i])
                    r += abs(B[i, k])
            if c == 0.0 or r == 0.0:
                continue
            f = 1.0
            s = c + r
            while c < r / 2.0:
                c *= 2.0
                r /= 2.0
                f *= 2.0
            while c >= r * 2.0:
                c /= 2.0
                r *= 2.0
                f /= 2.0
            if c + r < 0.95 * s:
                converged = False
                d[i] *= f
                for k in range(n):
                    B[i, k] /= f
                    B[k, i] *= f
    return d, B


def phi_functions(A):
    """(φ1(A), φ2(A)) as new C-contiguous arrays."""
    d, A = balancing(A)
    phi1, phi2 = phi_functions_balanced(A)
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            phi1[i, j] *= d[i] / d[j]
            phi2[i, j] *= d[i] / d[j]
    return phi1, phi2


def phi_functions_balanced(A):
    n = A.shape[0]
    norm = 0.0
    for j in range(n):
        column = 0.0
        for i in range(n):
            column += abs(A[i, j])
        norm = max(norm, column)
    squarings = 0
    if norm > SCALED_NORM:
        squarings = int(math.ceil(math.log2(norm / SCALED_NORM)))
    B = A * (0.5 ** squarings)
    identity = np.eye(n)
    # Horner: φ2(B) ≈ Σ_{j ≤ DEGREE} B^j / (j + 2)!
    phi2 = identity * _INVERSE_FACTORIAL[DEGREE + 2]
    for j in range(DEGREE - 1, -1, -1):
        phi2 = product(B, phi2) + identity * _INVERSE_FACTORIAL[j + 2]
    phi1 = identity + product(B, phi2)
    expo = identity + product(B, phi1)
    for _ in range(squarings):
        phi2 = 0.25 * (product(phi1, phi1) + 2.0 * phi2)
        phi1 = 0.5 * product(phi1, expo + identity)
        expo = product(expo, expo)
    return phi1, phi2
