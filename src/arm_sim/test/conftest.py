"""What arm_sim's tests share: the matrices φ is computed of, the published parameter reference, and, for the
node tests, in-process rclpy (a context of its own on a leased ROS_DOMAIN_ID, loopback only) with a probe node
that drives the node under test with real messages and keeps what it publishes."""
import numpy as np
import pytest
from node_probe import Probe, probe_for, ros_context  # noqa: F401  (fixtures: tests/support)
from parameter_reference import published_rows  # noqa: F401  (a fixture: tests/support)


def _stiff_badly_scaled(seed):
    """A stable matrix with eigenvalues from −1 to −3·10⁶ (times h = 10⁻⁴) in units of very unlike size (its
    eigenvectors well conditioned, so that both methods' rounding stays small: flex2's own are below)."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(8, 8)))
    A = Q @ np.diag(-np.logspace(0, 6.5, 8)) @ Q.T * 1e-4
    scale = np.diag(10.0 ** rng.uniform(-3, 3, 8))
    return scale @ A @ np.linalg.inv(scale)


@pytest.fixture
def stiff_badly_scaled():
    """seed -> an 8×8 stiff, badly scaled, stable matrix."""
    return _stiff_badly_scaled


@pytest.fixture
def flex2_closed_loops():
    """h·W of flex2 open and closed by the published K (the sign that makes it stable), at rest and on the
    way to the point case's reference: the matrices the simulator refreshes φ of."""
    from arm_flex2.gains import PUBLISHED_K
    from arm_flex2.model import Flex2Params
    from arm_flex2.plant import Flex2Plant
    stepper = Flex2Plant(Flex2Params(), 1e-3, 10).stepper
    loops = []
    for x in (np.zeros(8), np.array([0.5, 1.0, 0.8, -2.0, 0.5, 3.0, 0.8, -1.0])):
        W = stepper._state_jacobian(x)
        closed = [W - stepper._B @ (sign * PUBLISHED_K) for sign in (1, -1)]
        loops += [stepper._h * W, *(stepper._h * c for c in closed if np.linalg.eigvals(c).real.max() < 0)]
    assert len(loops) == 4
    return loops
