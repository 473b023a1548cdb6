"""arm_rrr.geometry: the arm drawn in the vertical x-z plane, its joints where the kinematics put them."""
import math

import numpy as np

from arm_rrr.geometry import geometry


def test_a_known_pose_is_drawn_with_the_configured_links():
    # Link 1 straight up, link 2 along +x, link 3 down: (0, 0) → (0, 1.0) → (0.8, 1.0) → (0.8, 0.5) in (x, y).
    figure = geometry({"lengths": [1.0, 0.8, 0.5], "masses": [5.0, 2.0, 1.0], "thickness": 0.1, "g": 9.81})(
        [math.pi / 2, -math.pi / 2, -math.pi / 2])
    np.testing.assert_allclose(figure.chain, [[0, 0, 0], [0, 0, 1.0], [0.8, 0, 1.0], [0.8, 0, 0.5]], atol=1e-12)
    np.testing.assert_allclose(figure.motors, figure.chain[:3])     # a motor at each joint
    assert figure.rotor_marks is None


def test_the_planes_y_is_drawn_as_z_against_gravity():
    figure = geometry({"lengths": [1.0, 1.0, 1.0], "masses": [5.0, 2.0, 1.0], "thickness": 0.1, "g": 9.81})(
        [0.3, 0.4, -0.2])
    phi = np.cumsum([0.3, 0.4, -0.2])
    tip = [np.sum(np.cos(phi)), 0.0, np.sum(np.sin(phi))]
    np.testing.assert_allclose(figure.chain[-1], tip, atol=1e-12)
    assert np.all(figure.chain[:, 1] == 0.0)
