"""flex2 drawn: two links in the vertical x-z plane, θ from the upright, θ2 relative to link 1; the motors at the
base and the elbow, each with a mark at its rotor angle (θM2, like θ2, relative to link 1)."""
import math

import numpy as np
import pytest

from arm_flex2.geometry import ROTOR_MARK, geometry


def up(length, angle):
    """A segment of `length` at `angle` from the upright, in the x-z plane (z up)."""
    return length * np.array([math.sin(angle), 0.0, math.cos(angle)])


@pytest.mark.parametrize("positions", [(0.0, 0.0, 0.0, 0.0), (math.pi / 3, math.pi / 2, 1.0, 1.6),
                                       (-0.4, 2.5, -0.3, 2.0)])
def test_the_figure_is_the_arm_at_its_joint_positions(positions):
    th1, th2, m1, m2 = positions
    L1, L2 = 0.9, 0.4
    figure = geometry({"L1": L1, "L2": L2, "m1": 2.0})(positions)
    elbow = up(L1, th1)
    assert np.allclose(figure.chain, [np.zeros(3), elbow, elbow + up(L2, th1 + th2)], atol=1e-15)
    assert np.allclose(figure.motors, [np.zeros(3), elbow], atol=1e-15)
    # The rotor marks are a quarter of link 1 long, whatever link 2's length.
    assert np.allclose(figure.rotor_marks, [up(0.25 * L1, m1), elbow + up(0.25 * L1, th1 + m2)], atol=1e-15)
    assert ROTOR_MARK == 0.25


def test_the_arm_at_rest_upright_reaches_both_links_high_and_the_default_is_table2s():
    figure = geometry({})(np.zeros(4))
    assert np.allclose(figure.chain[-1], [0.0, 0.0, 1.6]) and figure.reach == pytest.approx(1.6)
    # A spring's twist shows: the mark leaves the link when the motor's angle differs from it.
    twisted = geometry({})(np.array([0.0, 0.0, 0.5, 0.0]))
    assert not np.allclose(twisted.rotor_marks[0], figure.rotor_marks[0])
    assert np.allclose(twisted.rotor_marks[1], figure.rotor_marks[1])
