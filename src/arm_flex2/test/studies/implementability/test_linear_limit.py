"""The linear zoh limit of the published K (arm_flex2.studies.implementability.linear_limit): Schur stability of
Ad − Bd·K at the model's linearisations along the reference, checked against docs/flex2-model.md's values and,
where it gives none, against a second method independent of the module's code."""
import numpy as np
import pytest

from arm_flex2 import model as fm
from arm_flex2.model import Flex2Params
from arm_flex2.references import reference
from arm_flex2.studies.implementability import linear_limit as ll
from arm_flex2.studies.implementability.study import CASES, published_gain

POINT = CASES[0]


def _point_params(variant):
    p = Flex2Params(m2=POINT["m2"], L2=POINT["L2"], variant=variant)
    return p, published_gain(p)


def zoh_limit_by_a_second_method(params, K, states, lo=1e-7, hi=1e-2, ratio=1.01):
    """The linear zoh limit computed independently of the module, to check it where no spec value exists: its
    own Jacobian (central differences of the model's derivative, another step), scipy's zoh discretisation
    (signal.cont2discrete) in place of gains.zoh_model, and a plain geometric scan (1 % apart) in place of
    the module's scan-and-bisect. Returns the last stable period of the scan."""
    from scipy.signal import cont2discrete
    f, B = fm.derivative_function(params), fm.input_matrix(params)

    def jacobian(x, h=1e-6):
        cols = []
        for j in range(8):
            d = np.zeros(8)
            d[j] = h * max(1.0, abs(x[j]))
            cols.append((f(x + d, np.zeros(2)) - f(x - d, np.zeros(2))) / (2 * d[j]))
        return np.array(cols).T

    As = [jacobian(np.asarray(x, dtype=float)) for x in states]
    Ts, last_stable = lo, 0.0
    while Ts <= hi:
        with np.errstate(all="ignore"):
            for A in As:
                Ad, Bd, *_ = cont2discrete((A, B, np.eye(8), np.zeros((8, 2))), Ts, method="zoh")
                M = Ad - Bd @ K
                if not np.all(np.isfinite(M)) or max(abs(np.linalg.eigvals(M))) >= 1.0:
                    return last_stable
        last_stable, Ts = Ts, Ts * ratio
    return last_stable


def test_linear_limit_point_published_matches_spec_worst_over_the_start():
    # docs/flex2-model.md's ≈ 1.4e-4 s is the worst over the trajectory, which starts at x(0) = 0 (θ2 = 0, the
    # straight arm); at the point reference itself (θ2 = π/2) the loop tolerates about 4× more.
    p, K = _point_params("published")
    with_start = ll.linear_zoh_limit(p, K, "point", [0.0], extra_states=[np.zeros(8)])
    assert 1.4e-4 / 2 <= with_start <= 1.4e-4 * 2
    # No spec value at the reference: the second method's, within its 1 % grid.
    at_reference = ll.linear_zoh_limit(p, K, "point", [0.0])
    x_ref = reference("point", 0.0)[0]
    assert at_reference == pytest.approx(zoh_limit_by_a_second_method(p, K, [x_ref]), rel=0.012)
    assert at_reference > 3 * with_start
    # The limit is a real boundary of the zoh closed loop: Schur-stable just below, not just above.
    A = ll.linearisations(p, "point", [], [np.zeros(8)])
    B = fm.input_matrix(p)
    assert ll.schur_stable(A, B, K, 0.99 * with_start)
    assert not ll.schur_stable(A, B, K, 1.01 * with_start)


def test_linear_limit_point_physical_matches_spec():
    p, K = _point_params("physical")
    with_start = ll.linear_zoh_limit(p, K, "point", [0.0], extra_states=[np.zeros(8)])
    assert 6.5e-5 / 2 <= with_start <= 6.5e-5 * 2


def test_linear_limit_rotating_is_microseconds_and_sees_the_trajectory():
    case = CASES[1]   # m2 = 1, L2 = 0.05
    p = Flex2Params(m2=case["m2"], L2=case["L2"], variant="published")
    K = published_gain(p)
    samples = np.linspace(0, 20, 21)
    worst = ll.linear_zoh_limit(p, K, "rotating", samples, rel_tol=1e-2)
    # No spec value: the second method's, within the module's 1 % tolerance and the scan's 1 % grid.
    states = [reference("rotating", float(t))[0] for t in samples]
    assert worst == pytest.approx(zoh_limit_by_a_second_method(p, K, states), rel=0.025)
    assert worst < 1e-5   # microseconds: the rotating case cannot run as a sampled loop at any practical period
    # Worst over the trajectory: never above the limit at any single sample.
    single = ll.linear_zoh_limit(p, K, "rotating", [1.0], rel_tol=1e-2)
    assert worst <= single * 1.02


