"""Gain design: control.lqr on chapter 3's linearisation reproduces the published K."""
import numpy as np
import pytest

from arm_control.flex2 import gains as fg
from arm_models.flex2 import model as fm


def test_lqr_on_chapter3_A_reproduces_the_published_K():
    p = fm.Flex2Params()
    K = fg.lqr_gain(fg.chapter3_state_matrix(p), fm.input_matrix(p), fg.PUBLISHED_Q, fg.PUBLISHED_R)
    rel = np.abs(K - fg.PUBLISHED_K) / np.abs(fg.PUBLISHED_K)
    typo = (0, 6)
    others = np.ones_like(rel, dtype=bool)
    others[typo] = False
    assert rel[others].max() < 1e-3
    # The 16th entry: the printed −1086.83 is −1036.87 by the design, mirroring K[1,0] = 1036.83.
    assert K[typo] == pytest.approx(-fg.PUBLISHED_K[1, 0], rel=1e-4)


def test_printed_Q88_does_not_reproduce_K():
    """The text prints 1e9 as Q's last entry; that gives a visibly different K (so 1e2 is the reading)."""
    p = fm.Flex2Params()
    Q = fg.PUBLISHED_Q.copy()
    Q[7, 7] = 1e9
    K = fg.lqr_gain(fg.chapter3_state_matrix(p), fm.input_matrix(p), Q, fg.PUBLISHED_R)
    assert np.max(np.abs(K - fg.PUBLISHED_K) / np.abs(fg.PUBLISHED_K)) > 0.05


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_published_gain_is_oriented_to_stabilise_the_variant(variant):
    p = fm.Flex2Params(variant=variant)
    d = fg.design(p, "published")
    A, B = fg.operating_linearisation(p)
    assert np.linalg.eigvals(A - B @ d["K"]).real.max() < 0
    expected_sign = 1 if variant == "published" else -1
    assert np.array_equal(d["K"], expected_sign * fg.PUBLISHED_K)


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_lqr_design_stabilises_its_linearisation(variant):
    p = fm.Flex2Params(variant=variant)
    d = fg.design(p, "lqr")
    A, B = fg.operating_linearisation(p)
    assert np.linalg.eigvals(A - B @ d["K"]).real.max() < 0


def test_dlqr_design_is_stable_on_the_zoh_model_at_1ms():
    p = fm.Flex2Params(variant="physical")
    d = fg.design(p, "dlqr", Ts=1e-3)
    A, B = fg.operating_linearisation(p)
    Ad, Bd = fg.zoh_model(A, B, 1e-3)
    assert np.abs(np.linalg.eigvals(Ad - Bd @ d["K"])).max() < 1


def test_zoh_model_matches_expm_series_for_a_small_system():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    Ad, Bd = fg.zoh_model(A, B, 0.1)
    # Exact solution of the ZOH step for this A (eigenvalues −1, −2).
    from scipy.linalg import expm
    assert np.allclose(Ad, expm(A * 0.1))
    assert np.allclose(Bd, np.linalg.solve(A, (expm(A * 0.1) - np.eye(2)) @ B))
