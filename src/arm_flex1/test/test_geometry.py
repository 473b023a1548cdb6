"""flex1 drawn: one link of length 2L hanging from its joint (θ = 0 straight down, as the gravity torque
M g L sin θ has it), the motor at the joint with a mark a quarter of the link long at its rotor angle."""
import math

import numpy as np
import pytest

from arm_flex1.geometry import geometry


def down(length, angle):
    """A segment of `length` at `angle` from hanging down, in the x-z plane (z up)."""
    return length * np.array([math.sin(angle), 0.0, -math.cos(angle)])


@pytest.mark.parametrize("link, motor", [(0.0, 0.0), (1.0, 1.3), (-2.5, 0.4)])
def test_the_figure_is_the_link_at_its_angle_and_the_rotor_mark_at_the_motors(link, motor):
    figure = geometry({"L": 0.4, "M": 3.0})([link, motor])
    assert np.allclose(figure.chain, [np.zeros(3), down(0.8, link)], atol=1e-15)   # the link is 2L long
    assert np.array_equal(figure.motors, np.zeros((1, 3)))
    assert np.allclose(figure.rotor_marks, [down(0.2, motor)], atol=1e-15)


def test_the_default_link_hangs_0_6_m_and_reaches_as_far_upright():
    hanging, upright = geometry({})([0.0, 0.0]), geometry({})(np.array([math.pi, math.pi]))
    assert np.allclose(hanging.chain[-1], [0.0, 0.0, -0.6]) and np.allclose(upright.chain[-1], [0.0, 0.0, 0.6])
    assert hanging.reach == pytest.approx(0.6) == upright.reach
