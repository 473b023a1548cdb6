"""arm_rpp.geometry: the cylindrical arm drawn, a column turning by θ1, a carriage at d2, an arm of extension d3."""
import math

import numpy as np
import pytest

from arm_rpp.geometry import BASE_HEIGHT, geometry


def test_the_column_the_carriage_and_the_radial_arm():
    figure = geometry({})([math.pi / 2, 0.2, 0.5])
    carriage = [0.0, 0.0, BASE_HEIGHT + 0.2]
    np.testing.assert_allclose(figure.chain, [[0, 0, 0], carriage, [0.0, 0.5, BASE_HEIGHT + 0.2]], atol=1e-12)
    np.testing.assert_allclose(figure.motors, [[0, 0, 0], carriage])   # the revolute drive, the prismatic ones


@pytest.mark.parametrize("theta1", [0.0, 0.7, -2.0])
def test_the_arm_points_along_theta1_in_the_horizontal_plane(theta1):
    tip = geometry({})([theta1, -0.1, 0.3]).chain[-1]
    np.testing.assert_allclose(tip, [0.3 * math.cos(theta1), 0.3 * math.sin(theta1), BASE_HEIGHT - 0.1], atol=1e-12)


def test_a_small_negative_carriage_height_stays_above_the_floor():
    assert BASE_HEIGHT == 1.0
    assert geometry({})([0.0, -0.5, 0.2]).chain[1, 2] == pytest.approx(0.5)


def test_auxiliary_states_after_the_joints_are_not_drawn():
    plain = geometry({})([0.4, 0.2, 0.5])
    with_aux = geometry({})([0.4, 0.2, 0.5, 7.0, -3.0])
    np.testing.assert_array_equal(with_aux.chain, plain.chain)
