"""flex2's reference trajectories (section 3): the point of 3.1 and the rotating excitation of 3.2–3.5."""
import math

import numpy as np
import pytest

from arm_flex2.references import POINT, REFERENCES, reference


def test_the_point_reference_holds_section_3_1s_angles_at_rest():
    assert POINT == (math.pi / 3, math.pi / 2)
    for t in (0.0, 7.5):
        x, rate = reference("point", t)
        assert np.array_equal(x, [math.pi / 3, 0, math.pi / 2, 0, math.pi / 3, 0, math.pi / 2, 0])
        assert np.array_equal(rate, np.zeros(8))


def test_another_set_point_moves_links_and_motors_alike():
    x, rate = reference("point", 1.0, (0.25, -1.5))
    assert np.array_equal(x, [0.25, 0, -1.5, 0, 0.25, 0, -1.5, 0]) and not rate.any()


def test_rotating_reference_and_its_rate_are_consistent_and_unwrapped():
    t, h = 17.3, 1e-6
    x, rate = reference("rotating", t)
    x2, _ = reference("rotating", t + h)
    assert np.allclose((x2 - x) / h, rate, atol=1e-5)
    assert x[2] == pytest.approx(math.sin(t) + t) and x[2] > 2 * math.pi


@pytest.mark.parametrize("t", [0.0, 1.3, 4.0])
def test_the_rotating_reference_is_eqs_3_2_to_3_5(t):
    """x̃1 = x̃5 = θ̃1 at rest; x̃3 = x̃7 = sin t + t, x̃4 = x̃8 = cos t + 1, their rates cos t + 1 and −sin t."""
    x, rate = reference("rotating", t, (0.4, 9.0))     # the second angle is not used: link 2 spins
    q, v, a = math.sin(t) + t, math.cos(t) + 1, -math.sin(t)
    assert np.array_equal(x, [0.4, 0, q, v, 0.4, 0, q, v])
    assert np.array_equal(rate, [0, 0, v, a, 0, 0, v, a])
    assert np.array_equal(reference("rotating", t)[0][[0, 4]], [math.pi / 3] * 2)


def test_an_unknown_reference_is_refused_naming_the_choices():
    assert REFERENCES == ("point", "rotating")
    with pytest.raises(ValueError, match=r"^reference must be one of \('point', 'rotating'\), got 'circle'$"):
        reference("circle", 0.0)
