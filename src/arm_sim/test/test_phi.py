"""φ1 and φ2 by scaling and squaring (arm_sim.phi): against scipy's expm of the block matrix that holds
them, on flex2's own closed loops and on badly scaled stiff matrices, and the balancing it relies on (the
compiled code against this Python: test_phi_compiled)."""
import math

import numpy as np
import pytest
from scipy.linalg import expm

from arm_sim import phi
from arm_sim.stiff_step import phi_functions


def scipy_phi(A):
    n = A.shape[0]
    block = np.zeros((3 * n, 3 * n))
    block[:n, :n], block[:n, n:2 * n], block[n:2 * n, 2 * n:] = A, np.eye(n), np.eye(n)
    E = expm(block)
    return E[:n, n:2 * n], E[:n, 2 * n:]


def relative(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize("seed", range(6))
def test_phi_agrees_with_scipys_block_exponential_on_stiff_badly_scaled_matrices(seed, stiff_badly_scaled):
    # The reference is scipy's expm of the balanced matrix, taken back by the same exact similarity: on the
    # matrix as it is scipy itself is off by up to 2·10⁻¹¹ here, ours by 6·10⁻¹⁴ (both against a 40-digit
    # mpmath expm).
    A = stiff_badly_scaled(seed)
    d, B = phi.balancing(A)
    back = d[:, None] / d[None, :]
    p1, p2 = (p * back for p in scipy_phi(B))
    q1, q2 = phi_functions(A)
    assert relative(q1, p1) < 1e-12 and relative(q2, p2) < 1e-12


def test_phi_agrees_with_scipy_on_flex2s_own_jacobians(flex2_closed_loops):
    for A in flex2_closed_loops:
        (p1, p2), (q1, q2) = scipy_phi(A), phi_functions(A)
        assert relative(q1, p1) < 1e-12 and relative(q2, p2) < 1e-12


def test_phi_of_zero_and_of_a_scalar_are_their_series():
    p1, p2 = phi_functions(np.zeros((3, 3)))
    assert np.array_equal(p1, np.eye(3)) and np.array_equal(p2, np.eye(3) / 2)
    z = -7.5
    p1, p2 = phi_functions(np.array([[z]]))
    assert p1[0, 0] == pytest.approx(np.expm1(z) / z, rel=1e-14)
    assert p2[0, 0] == pytest.approx((np.expm1(z) - z) / z ** 2, rel=1e-13)


def test_balancing_is_an_exact_power_of_two_similarity_that_shrinks_the_norm(stiff_badly_scaled):
    A = stiff_badly_scaled(3)
    d, B = phi.balancing(A)
    assert np.all(np.log2(d) == np.round(np.log2(d)))
    assert np.array_equal(B, (A / d[:, None]) * d[None, :])
    assert np.abs(B).sum(0).max() < 0.01 * np.abs(A).sum(0).max()


def off_diagonal_norms(B):
    """(column, row) 1-norms of B without its diagonal, per index."""
    off = np.abs(B - np.diag(np.diag(B)))
    return off.sum(axis=0), off.sum(axis=1)


def test_balancing_stops_where_no_power_of_two_on_one_index_shrinks_its_norms_by_5_percent(stiff_badly_scaled,
                                                                                           flex2_closed_loops):
    """Parlett and Reinsch's fixed point: for each index, rescaling it by any power of two leaves its column and
    row norms' sum above 95 % of what it is (the rule that ends the iterations)."""
    for A in [stiff_badly_scaled(5), *flex2_closed_loops]:
        d, B = phi.balancing(A)
        c, r = off_diagonal_norms(B)
        for i in range(len(d)):
            if c[i] == 0.0 or r[i] == 0.0:
                continue
            for k in range(-12, 13):
                f = 2.0 ** k
                assert c[i] * f + r[i] / f >= 0.95 * (c[i] + r[i]) * (1 - 1e-12), (i, k)


def test_an_index_with_an_empty_row_or_column_is_left_as_it_is():
    A = np.array([[-1.0, 1e6, 0.0], [0.0, -2.0, 0.0], [3.0, 0.0, -4.0]])   # column 1 and row 1 hold only 1e6, 0
    d, B = phi.balancing(A)
    assert d[1] == 1.0 and np.array_equal(B, (A / d[:, None]) * d[None, :])
    d, B = phi.balancing(np.diag([-1.0, -2.0]))
    assert d.tolist() == [1.0, 1.0]


def test_a_matrix_already_within_the_scaled_norm_needs_no_squaring_and_matches_its_series():
    A = np.array([[-0.2, 0.1], [0.05, -0.15]])                 # 1-norm 0.25 ≤ 1/2
    p1, p2 = phi.phi_functions_balanced(A.copy())
    series1 = sum(np.linalg.matrix_power(A, k) / math.factorial(k + 1) for k in range(30))
    series2 = sum(np.linalg.matrix_power(A, k) / math.factorial(k + 2) for k in range(30))
    assert np.allclose(p1, series1, rtol=1e-15, atol=1e-16) and np.allclose(p2, series2, rtol=1e-15, atol=1e-16)


def test_the_product_is_the_matrix_product():
    rng = np.random.default_rng(4)
    a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    a[1, 2] = 0.0
    a[0, 0] = 1.0
    assert np.allclose(phi.product(a, b), a @ b, rtol=1e-15, atol=1e-15)
