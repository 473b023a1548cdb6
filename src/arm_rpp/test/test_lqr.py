"""arm_rpp.lqr: the per-joint LQR of section 3.2, the weights that reproduce the published gains, and the
tracker u = u_r − k (x − x_r) against continuous state feedback."""
import math

import numpy as np
import pytest

from arm_rpp.lqr import (
    GAIN_SETS, PUBLISHED_GAINS, LqrTracker, equilibrium, gain_set, implied_control_weight, lqr_gain, printed_weights,
    published_tracker, relative_gain_error, reproducing_weights, tracker)
from arm_rpp.model import JOINT_NAMES, joint_matrices


# Section 3.2 of the source, as printed: u = −k x, and the weights (Q, R).
SECTION_3_2_GAINS = {"joint1": [-0.0100, -0.0001, -1.3334, -1.0329], "joint2": [-0.0141, -0.0368],
                     "joint3": [-8.6145, -12.4583, -18.4413, -28.5162]}


def test_the_published_gains_and_weights_are_section_3_2s():
    assert {j: list(k) for j, k in PUBLISHED_GAINS.items()} == SECTION_3_2_GAINS
    for joint, (q, r) in (("joint1", (np.eye(4), 100.0)), ("joint2", ([[2.0, 2.0], [2.0, 2.0]], 100.0)),
                          ("joint3", (np.eye(4), 10.0))):
        printed_q, printed_r = printed_weights(joint)
        np.testing.assert_array_equal(printed_q, q)
        assert printed_r == r
        assert reproducing_weights(joint)[1] == (1e4 if joint != "joint3" else 10.0)
        np.testing.assert_array_equal(reproducing_weights(joint)[0], q)


def test_the_weights_handed_out_are_copies():
    q, _ = printed_weights("joint1")
    q[0, 0] = 99.0
    assert printed_weights("joint1")[0][0, 0] == 1.0
    q, _ = reproducing_weights("joint2")
    q[0, 0] = 99.0
    assert reproducing_weights("joint2")[0][0, 0] == 2.0


def test_an_unknown_joint_is_refused_naming_the_joints():
    for call in (lambda: printed_weights("joint4"), lambda: reproducing_weights("joint4"),
                 lambda: gain_set("joint4"), lambda: lqr_gain("joint4", np.eye(2), 1.0)):
        with pytest.raises(ValueError, match=r"^joint must be one of \('joint1', 'joint2', 'joint3'\), got 'joint4'$"):
            call()


def test_the_implied_control_weight_and_the_relative_error():
    assert implied_control_weight(2.0, 0.0141) == pytest.approx(2.0 / 0.0141 ** 2)
    assert implied_control_weight(1.0, -0.01) == pytest.approx(1e4)
    with pytest.raises(ValueError, match=r"^k1 = 0 implies no finite R$"):
        implied_control_weight(1.0, 0.0)
    np.testing.assert_allclose(relative_gain_error([1.0, -2.0], [2.0, -1.0]), [0.5, 1.0])


def test_the_equilibrium_of_a_damped_oscillator_by_hand():
    """ẋ = (x2, −x1 − x2 + u): at rest on x1 = r, u = r."""
    a, b = np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([0.0, 1.0])
    x_r, u_r = equilibrium(a, b, 3.0)
    np.testing.assert_allclose(x_r, [3.0, 0.0], atol=1e-15)
    assert u_r == pytest.approx(3.0)
    with pytest.raises(np.linalg.LinAlgError):              # a zero at s = 0: no input holds a position
        equilibrium(np.zeros((2, 2)), np.array([0.0, 0.0]), 1.0)


def test_the_tracker_by_hand():
    """k = (1, 2) on the oscillator: u = u_r − k (x − x_r) = 2 − (1·(0.5 − 2) + 2·0.3) = 2.9 for r = 2;
    A − B k = [[0, 1], [−2, −3]] has the poles −1 and −2."""
    law = LqrTracker([1.0, 2.0], np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([[0.0], [1.0]]))
    assert law.command(2.0, [0.5, 0.3]) == pytest.approx(2.9)
    assert law.command(0.0, [0.0, 0.0]) == 0.0
    np.testing.assert_allclose(sorted(law.closed_loop_poles().real), [-2.0, -1.0])
    with pytest.raises(ValueError, match=r"^k \(3,\), A \(2, 2\), B \(2,\) do not match$"):
        LqrTracker([1.0, 2.0, 3.0], np.eye(2), np.ones(2))
    with pytest.raises(ValueError, match=r"^k \(2,\), A \(3, 3\), B \(2,\) do not match$"):
        LqrTracker([1.0, 2.0], np.eye(3), np.ones(2))


def test_the_gain_sets():
    assert GAIN_SETS == ("published", "reproducing_weights", "printed_weights")
    np.testing.assert_array_equal(gain_set("joint2"), SECTION_3_2_GAINS["joint2"])
    np.testing.assert_array_equal(gain_set("joint3", "printed_weights"), lqr_gain("joint3", np.eye(4), 10.0))
    np.testing.assert_array_equal(gain_set("joint1", "reproducing_weights"), lqr_gain("joint1", np.eye(4), 1e4))
    with pytest.raises(ValueError, match=r"^gain set must be one of \('published', 'reproducing_weights', "
                                         r"'printed_weights'\), got 'best'$"):
        gain_set("joint1", "best")


def test_a_tracker_is_the_gain_set_on_the_printed_model():
    a, b = joint_matrices("printed_state_space", "joint3")
    law = tracker("joint3", "printed_weights")
    np.testing.assert_array_equal(law.a, a)
    np.testing.assert_array_equal(law.b, b)
    np.testing.assert_array_equal(law.k, gain_set("joint3", "printed_weights"))
    np.testing.assert_array_equal(published_tracker("joint1").k, SECTION_3_2_GAINS["joint1"])
    np.testing.assert_array_equal(tracker("joint2").k, SECTION_3_2_GAINS["joint2"])     # the published by default


def matches_published(k, published):
    """Within 0.1 %, or within the rounding of the printed value (4 decimals, as the source prints them)."""
    k, published = np.asarray(k), np.asarray(published)
    return bool(np.all((relative_gain_error(k, published) <= 1e-3) | (np.abs(k - published) <= 0.5e-4)))


@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_reproducing_weights_give_the_published_gains(joint):
    k = lqr_gain(joint, *reproducing_weights(joint))
    assert matches_published(k, PUBLISHED_GAINS[joint])
    # Every entry but joint 2's first is within 0.1 %; that one, −0.0141, is −0.014142 rounded to 4 decimals.
    errors = relative_gain_error(k, PUBLISHED_GAINS[joint])
    within = errors <= 1e-3
    if joint == "joint2":
        assert within.tolist() == [False, True] and round(k[0], 4) == PUBLISHED_GAINS[joint][0]
    else:
        assert within.all()


def test_the_position_gain_fixes_r_for_joints_1_and_2():
    """A's first column is zero ⇒ k1 = ±√(Q11/R): the published k1 implies R ≈ 10⁴ (to its printed digits)."""
    for joint in ("joint1", "joint2"):
        q, _ = printed_weights(joint)
        for r in (7.0, 300.0, 1e4):
            assert abs(lqr_gain(joint, q, r)[0]) == pytest.approx(math.sqrt(q[0, 0] / r), rel=1e-6)
        k1 = abs(PUBLISHED_GAINS[joint][0])
        lo = implied_control_weight(q[0, 0], k1 + 0.5e-4)
        hi = implied_control_weight(q[0, 0], k1 - 0.5e-4)
        assert lo <= 1e4 <= hi
        assert reproducing_weights(joint)[1] == 1e4


def test_joint1_last_digits_point_to_a43_of_5_over_3():
    """With A[3, 2] = 5/3 (printed 1.667) joint 1's gains round to the published four decimals exactly."""
    import control

    a, b = joint_matrices("printed_state_space", "joint1")
    a[3, 2] = 5.0 / 3.0
    q, r = reproducing_weights("joint1")
    k = np.asarray(control.lqr(a, b.reshape(-1, 1), q, r)[0]).ravel()
    assert np.round(k, 4).tolist() == list(PUBLISHED_GAINS["joint1"])


@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_tracker_equilibrium_and_stability(joint):
    a, b = joint_matrices("printed_state_space", joint)
    x_r, u_r = equilibrium(a, b, 10.0)
    assert x_r[0] == 10.0
    assert a @ x_r + b * u_r == pytest.approx(np.zeros(len(b)), abs=1e-12)
    assert np.all(published_tracker(joint).closed_loop_poles().real < 0)


def test_printed_weights_reproduce_joint_3_only():
    assert np.max(relative_gain_error(lqr_gain("joint3", *printed_weights("joint3")), PUBLISHED_GAINS["joint3"])) \
        < 1e-5
    for joint in ("joint1", "joint2"):
        assert np.max(relative_gain_error(lqr_gain(joint, *printed_weights(joint)), PUBLISHED_GAINS[joint])) > 1.0


def test_joint1_lqr_position_pole_is_nearly_zero():
    """The published joint-1 gains leave a closed-loop pole at ≈ −3.5e-5 1/s: the position barely moves in 60 s."""
    slowest = max(published_tracker("joint1").closed_loop_poles().real)
    assert -1e-4 < slowest < 0
    from arm_rpp.experiment import simulate_step
    t, y, _ = simulate_step(1, "lqr", 60.0, 1e-2)
    assert y[-1] < 0.05


@pytest.mark.parametrize("joint", JOINT_NAMES)
def test_sampled_lqr_loop_matches_continuous_state_feedback(joint):
    tracker = published_tracker(joint)
    a, b = tracker.a, tracker.b
    x_r, u_r = equilibrium(a, b, 10.0)
    from scipy.integrate import solve_ivp

    from arm_rpp.experiment import simulate_step
    t, y, u = simulate_step(joint, "lqr", 20.0, 1e-3)
    # Continuous: ẋ = (A − B k)(x − x_r), x(0) = 0.
    acl = a - np.outer(b, tracker.k)
    ref = solve_ivp(lambda _, x: acl @ (x - x_r), (0, t[-1]), np.zeros(len(b)), t_eval=t, rtol=1e-10, atol=1e-10)
    assert np.max(np.abs(y - ref.y[0])) < 0.01  # 0.1 % of the step
    assert u[0] == pytest.approx(u_r + tracker.k @ x_r)
