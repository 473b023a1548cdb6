"""flex2's gravity feedforward at the reference state: eq 2.50 as printed, the physical gravity current, none."""
import numpy as np
import pytest

from arm_flex2 import model as fm
from arm_flex2.feedforward import FEEDFORWARDS, LastFeedforward, feedforward_current
from arm_flex2.references import reference

# Unequal masses and links: Table 2's m1 = m2, L1 = L2 cannot tell one from the other.
OTHER = dict(m1=1.5, m2=0.7, L1=0.9, L2=0.6, k_t=0.9)


@pytest.mark.parametrize("arm", [{}, OTHER], ids=["table2", "other"])
def test_physical_feedforward_holds_the_reference_against_gravity(arm):
    p = fm.Flex2Params(variant="physical", **arm)
    x_ref, _ = reference("point", 0.0)
    U = feedforward_current(p, "physical", x_ref)
    assert np.allclose(U * p.k_t, fm.gravity(p, x_ref[0], x_ref[2]))
    # A second method, independent of the model's code: the gradient (central differences) of eq 2.40's potential
    # V = m1 g L1 cos θ1 + m2 g (L1 cos θ1 + L2 cos(θ1 + θ2)), written out here; U = ∂V/∂θ / k_t.
    def V(th1, th2):
        return p.m1 * p.g * p.L1 * np.cos(th1) + p.m2 * p.g * (p.L1 * np.cos(th1) + p.L2 * np.cos(th1 + th2))
    th1, th2, h = x_ref[0], x_ref[2], 1e-6
    dV = np.array([V(th1 + h, th2) - V(th1 - h, th2), V(th1, th2 + h) - V(th1, th2 - h)]) / (2 * h)
    assert np.allclose(U, dV / p.k_t, rtol=1e-7)


def test_the_physical_gravity_current_is_the_one_docs_flex2_model_gives():
    U = feedforward_current(fm.Flex2Params(variant="physical"), "physical", reference("point", 0.0)[0])
    assert np.allclose(np.abs(U), [21.9, 4.9], rtol=5e-3)      # "the gravity current at rest is 21.9 / 4.9 A"


def test_published_feedforward_is_eq_2_50_as_printed():
    p = fm.Flex2Params(variant="published", **OTHER)
    x_ref, _ = reference("point", 0.0)
    G = fm.gravity(p, x_ref[0], x_ref[2])
    P = fm.link_inverse_inertia(p, x_ref[2])
    assert np.allclose(feedforward_current(p, "published", x_ref), [P[0] @ G, P[1] @ G])
    # It reads θ1 from x̃1 and θ2 from x̃3, nothing else of the state.
    moved = x_ref.copy()
    moved[[1, 3, 4, 5, 6, 7]] = 9.0
    assert np.array_equal(feedforward_current(p, "published", moved), feedforward_current(p, "published", x_ref))


def test_no_feedforward_is_zero_and_an_unknown_kind_is_refused():
    assert FEEDFORWARDS == ("published", "physical", "none")
    assert np.array_equal(feedforward_current(fm.Flex2Params(), "none", np.ones(8)), [0.0, 0.0])
    with pytest.raises(ValueError, match=r"^feedforward must be one of \('published', 'physical', 'none'\), "
                                         r"got 'eq2\.50'$"):
        feedforward_current(fm.Flex2Params(), "eq2.50", np.ones(8))


def test_the_last_feedforward_is_the_feedforward_of_each_reference_asked_for():
    p = fm.Flex2Params()
    last = LastFeedforward(p, "published")
    for t in (0.0, 0.0, 0.5, 0.5, 0.0):      # repeated and changed references
        x_ref, _ = reference("rotating", t)
        np.testing.assert_array_equal(last(x_ref), feedforward_current(p, "published", x_ref))
    with pytest.raises(ValueError):
        last(x_ref)[0] = 1.0                  # handed out again: nobody may change it


def test_the_last_feedforward_computes_once_per_reference():
    last = LastFeedforward(fm.Flex2Params(), "physical")
    x_ref, _ = reference("point", 0.0)
    first = last(x_ref)
    assert last(x_ref.copy()) is first              # the same x̃ again: the same array, not a new evaluation
    other = last(reference("point", 0.0, (0.1, 0.2))[0])
    assert other is not first and not np.array_equal(other, first)
    assert last(x_ref) is not first and np.array_equal(last(x_ref), first)   # only the last one is kept
