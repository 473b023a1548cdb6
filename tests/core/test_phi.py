"""φ1 and φ2 by scaling and squaring (arm_sim.phi): against scipy's expm of the block matrix that holds
them, on flex2's own closed loops and on badly scaled stiff matrices; the compiled code against the Python
it is compiled from, bit for bit; and the balancing it relies on."""
import numpy as np
import pytest
from scipy.linalg import expm

from arm_control.flex2.gains import PUBLISHED_K
from arm_models.flex2.model import Flex2Params
from arm_sim import phi
from arm_sim.flex2.plant import Flex2Plant
from arm_sim.stiff_step import phi_functions


def scipy_phi(A):
    n = A.shape[0]
    block = np.zeros((3 * n, 3 * n))
    block[:n, :n], block[:n, n:2 * n], block[n:2 * n, 2 * n:] = A, np.eye(n), np.eye(n)
    E = expm(block)
    return E[:n, n:2 * n], E[:n, 2 * n:]


def relative(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def stiff_badly_scaled(seed):
    """A stable matrix with eigenvalues from −1 to −3·10⁶ (times h = 10⁻⁴) in units of very unlike size (its
    eigenvectors well conditioned, so that both methods' rounding stays small: flex2's own are below)."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(8, 8)))
    A = Q @ np.diag(-np.logspace(0, 6.5, 8)) @ Q.T * 1e-4
    scale = np.diag(10.0 ** rng.uniform(-3, 3, 8))
    return scale @ A @ np.linalg.inv(scale)


def flex2_closed_loops():
    """h·W of flex2 open and closed by the published K (the sign that makes it stable), at rest and on the
    way to the point case's reference: the matrices the simulator refreshes φ of."""
    stepper = Flex2Plant(Flex2Params(), 1e-3, 10).stepper
    loops = []
    for x in (np.zeros(8), np.array([0.5, 1.0, 0.8, -2.0, 0.5, 3.0, 0.8, -1.0])):
        W = stepper._state_jacobian(x)
        closed = [W - stepper._B @ (sign * PUBLISHED_K) for sign in (1, -1)]
        loops += [stepper._h * W, *(stepper._h * c for c in closed if np.linalg.eigvals(c).real.max() < 0)]
    assert len(loops) == 4
    return loops


@pytest.mark.parametrize("seed", range(6))
def test_phi_agrees_with_scipys_block_exponential_on_stiff_badly_scaled_matrices(seed):
    # The reference is scipy's expm of the balanced matrix, taken back by the same exact similarity: on the
    # matrix as it is scipy itself is off by up to 2·10⁻¹¹ here, ours by 6·10⁻¹⁴ (both against a 40-digit
    # mpmath expm, 2026-12-23).
    A = stiff_badly_scaled(seed)
    d, B = phi.balancing(A)
    back = d[:, None] / d[None, :]
    p1, p2 = (p * back for p in scipy_phi(B))
    q1, q2 = phi_functions(A)
    assert relative(q1, p1) < 1e-12 and relative(q2, p2) < 1e-12


def test_phi_agrees_with_scipy_on_flex2s_own_jacobians():
    for A in flex2_closed_loops():
        (p1, p2), (q1, q2) = scipy_phi(A), phi_functions(A)
        assert relative(q1, p1) < 1e-12 and relative(q2, p2) < 1e-12


def test_phi_of_zero_and_of_a_scalar_are_their_series():
    p1, p2 = phi_functions(np.zeros((3, 3)))
    assert np.array_equal(p1, np.eye(3)) and np.array_equal(p2, np.eye(3) / 2)
    z = -7.5
    p1, p2 = phi_functions(np.array([[z]]))
    assert p1[0, 0] == pytest.approx(np.expm1(z) / z, rel=1e-14)
    assert p2[0, 0] == pytest.approx((np.expm1(z) - z) / z ** 2, rel=1e-13)


def test_the_compiled_code_gives_the_doubles_of_the_python_it_is_compiled_from():
    for A in [stiff_badly_scaled(11), *flex2_closed_loops()]:
        compiled, python = phi_functions(A), phi.phi_functions(A)
        assert all(np.array_equal(c, p) for c, p in zip(compiled, python))


def test_balancing_is_an_exact_power_of_two_similarity_that_shrinks_the_norm():
    A = stiff_badly_scaled(3)
    d, B = phi.balancing(A)
    assert np.all(np.log2(d) == np.round(np.log2(d)))
    assert np.array_equal(B, (A / d[:, None]) * d[None, :])
    assert np.abs(B).sum(0).max() < 0.01 * np.abs(A).sum(0).max()
