"""Gain design (arm_flex2.gains): chapter 3's gains as printed, control.lqr on chapter 3's linearisation reproduces
the published K, the LQR and dlqr designs on a variant's own linearisation, and the sign of K and K_i that stabilises."""
import numpy as np
import pytest

from arm_flex2 import gains as fg
from arm_flex2 import model as fm


# Chapter 3 as printed: K (rows u1, u2; columns e1…e8) and K_i (on e1, e3, e5, e7).
PRINTED_K = [[-708316.20, -5234.94, 989.1866, 1928.63, -705899.35, 74.669, -1086.83, 0.1509],
             [1036.8334, 1928.90, -707146.83, -3008.18, -989.18, 0.1509, -707630.34, 74.8439]]
PRINTED_KI = [[2179449.33, 224821.58, 2280104.28, 21848.79], [162457.09, 2950790.59, 170105.19, 300778.54]]


def test_the_published_gains_are_chapter_3s_as_printed():
    assert np.array_equal(fg.PUBLISHED_K, PRINTED_K) and np.array_equal(fg.PUBLISHED_KI, PRINTED_KI)
    assert fg.INTEGRATED_STATES == (0, 2, 4, 6)
    assert np.array_equal(fg.PUBLISHED_Q, np.diag([1e9, 1e2] * 4)) and np.array_equal(fg.PUBLISHED_R, 1e-3 * np.eye(2))
    # docs/flex2-model.md, "Gains": the sampled design's weights.
    assert np.array_equal(fg.DLQR_Q, np.diag([1e4, 1, 1e4, 1, 1e2, 1e-2, 1e2, 1e-2])) and np.array_equal(fg.DLQR_R,
                                                                                                    np.eye(2))
    assert np.array_equal(fg.POINT_OPERATING_STATE, [np.pi / 3, 0, np.pi / 2, 0, np.pi / 3, 0, np.pi / 2, 0])


def test_an_unknown_design_is_refused():
    with pytest.raises(ValueError, match=r"^gains must be published, lqr or dlqr, got 'pole_placement'$"):
        fg.design(fm.Flex2Params(), "pole_placement")


def test_a_gain_that_stabilises_neither_way_is_refused():
    A, B = np.eye(2), np.array([[1.0], [0.0]])        # the second mode is unstable and no input reaches it
    with pytest.raises(ValueError, match=r"^neither K nor −K stabilises the linearisation at the operating point$"):
        fg.orient_gain(np.array([[1.0, 1.0]]), A, B)
    stable = np.array([[-1.0, 0.0], [0.0, -2.0]])
    assert np.array_equal(fg.orient_gain(np.array([[0.5, 0.0]]), stable, B), [[0.5, 0.0]])   # K first
    assert np.array_equal(fg.orient_gain(np.array([[-3.0, 0.0]]), np.diag([1.0, -2.0]), B), [[3.0, 0.0]])


def test_chapter3s_state_matrix_reads_the_arm_at_its_operating_angles():
    p = fm.Flex2Params()
    assert np.array_equal(fg.chapter3_state_matrix(p), fg.chapter3_state_matrix(p, np.pi / 3, np.pi / 2))
    A = fg.chapter3_state_matrix(p, 0.2, 1.0)
    # Printed-sign P of the absolute-angle mass matrix: m11 = (m1 + m2) L1², m12 = m2 L1 L2 cos(θ1 − θ2).
    m11, m12, m22 = 2 * 0.64, 0.64 * np.cos(0.2 - 1.0), 0.64
    d = m11 * m22 - m12 ** 2
    P = -np.array([[m22, m12], [m12, m11]]) / d
    assert np.allclose(A[np.ix_([1, 3], [4, 6])], p.k_s * P) and np.allclose(A[np.ix_([1, 3], [1, 3])],
                                                                             -(p.k_a + p.b_s) * P)
    assert np.allclose(A[np.ix_([1, 3], [0, 2])], -p.k_s * P) and np.allclose(A[np.ix_([1, 3], [5, 7])], p.b_s * P)
    assert [A[i, i + 1] for i in (0, 2, 4, 6)] == [1.0] * 4
    # The motor rows as K was computed from them: only row 8 keeps a k_s entry (on x7).
    assert np.array_equal(A[5], [0, p.b_s / p.J, 0, 0, 0, -(p.b_s + p.b_v) / p.J, 0, 0])
    assert np.array_equal(A[7], [0, 0, 0, p.b_s / p.J, 0, 0, -p.k_s / p.J, -(p.b_s + p.b_v) / p.J])
    assert np.count_nonzero(A) == 2 * 8 + 4 + 2 + 3          # nothing else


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


def test_the_published_design_records_how_it_was_obtained():
    p = fm.Flex2Params()
    d = fg.design(p, "published", Ts=2e-3, Q=np.eye(8), R=np.eye(2))
    assert np.array_equal(d["K"], fg.PUBLISHED_K)
    assert {k: v for k, v in d.items() if k != "K"} == {"gains": "published", "Q": None, "R": None, "Ts": 2e-3,
                                                       "operating_state": fg.POINT_OPERATING_STATE.tolist()}


@pytest.mark.parametrize("gains, Q, R", [("lqr", fg.PUBLISHED_Q, fg.PUBLISHED_R), ("dlqr", fg.DLQR_Q, fg.DLQR_R)])
def test_an_lqr_design_uses_the_texts_or_the_given_weights(gains, Q, R):
    p = fm.Flex2Params(variant="physical")
    A, B = fg.operating_linearisation(p)
    default = fg.design(p, gains, 1e-3)
    expected = fg.lqr_gain(A, B, Q, R) if gains == "lqr" else fg.dlqr_gain(A, B, Q, R, 1e-3)
    assert np.array_equal(default["K"], expected)
    assert default["Q"] == np.diag(Q).tolist() and default["R"] == np.diag(R).tolist() and default["gains"] == gains
    given = fg.design(p, gains, 1e-3, 2 * Q, [[1.0, 0.0], [0.0, 3.0]])
    assert given["Q"] == (2 * np.diag(Q)).tolist() and given["R"] == [1.0, 3.0]
    assert not np.allclose(given["K"], default["K"])


def test_an_lqr_design_is_made_at_the_operating_state_it_is_given():
    p = fm.Flex2Params(variant="physical")
    other = fg.POINT_OPERATING_STATE + np.array([0.3, 0, -0.4, 0, 0.3, 0, -0.4, 0])
    d = fg.design(p, "lqr", operating_state=other)
    A, B = fg.operating_linearisation(p, other)
    assert np.array_equal(d["K"], fg.lqr_gain(A, B, fg.PUBLISHED_Q, fg.PUBLISHED_R))
    assert d["operating_state"] == other.tolist()
    assert np.array_equal(fg.operating_linearisation(p)[0], fm.jacobian(p, fg.POINT_OPERATING_STATE))
    assert np.array_equal(fg.operating_linearisation(p)[1], fm.input_matrix(p))


def test_the_integral_gain_is_the_sign_of_the_published_Ki_that_leaves_no_unstable_pole():
    """−K_i for the published variant (the printed sign puts poles at +2.2 and +3.2 s⁻¹: docs/flex2-model.md);
    two integrator poles stay at 0 whatever the sign (rank K_i = 2)."""
    p = fm.Flex2Params()
    A, B = fg.operating_linearisation(p)
    K = fg.orient_gain(fg.PUBLISHED_K, A, B)
    Ki = fg.integral_gain(K, A, B)
    assert np.array_equal(Ki, -fg.PUBLISHED_KI)
    C = np.zeros((4, 8))
    C[range(4), [0, 2, 4, 6]] = 1.0

    def poles(candidate):
        return np.linalg.eigvals(np.block([[A - B @ K, B @ candidate], [-C, np.zeros((4, 4))]]))
    assert poles(Ki).real.max() < 1e-6 and np.sum(np.abs(poles(Ki)) < 1e-6) == 2
    printed = np.sort(poles(fg.PUBLISHED_KI).real)[-2:]
    assert np.allclose(printed, [2.2, 3.2], atol=0.1)


def test_the_integral_gain_of_a_redesigned_K_is_refused():
    p = fm.Flex2Params(variant="physical")
    A, B = fg.operating_linearisation(p)
    with pytest.raises(ValueError, match=r"^neither sign of the published K_i keeps the loop stable \(max Re λ = "
                                         r"[0-9.e+-]+\)$"):
        fg.integral_gain(fg.design(p, "dlqr")["K"], A, B)
