"""arm_rrr.planning.square_task: the square in time against the appendix's own polynomials, the orientation
profile through its vertices, and the source's time grid."""
import numpy as np
import pytest

from arm_rrr.planning.square_task import (DT, PATH_DURATION, SIDE_DURATION, SQUARE_VERTICES, orientation_profile,
                                         quintic, square_path, time_grid)


def test_quintic_boundary_values():
    p0, p1, duration = np.array([1.0, -2.0]), np.array([3.0, 5.0]), 0.7
    for t, expected in ((0.0, p0), (duration, p1)):
        p, v, a = quintic(p0, p1, duration, t)
        assert np.allclose(p, expected) and np.allclose(v, 0.0) and np.allclose(a, 0.0)
    p, v, a = quintic(p0, p1, duration, duration / 2)
    assert np.allclose(p, (p0 + p1) / 2)
    assert np.allclose(v, 1.875 * (p1 - p0) / duration)  # peak speed 15/8 Δ/T at mid-time
    assert np.allclose(a, 0.0)


def test_quintic_derivatives_are_consistent():
    t = np.linspace(0.0, 0.5, 5001)
    p, v, a = quintic(0.0, 0.5, 0.5, t)
    assert np.allclose(np.gradient(p, t, edge_order=2), v, atol=1e-6)
    assert np.allclose(np.gradient(v, t, edge_order=2), a, atol=1e-5)


def test_square_path_matches_the_appendix_polynomials():
    # Appendix F, side A: y = 1.5 + 40 t³ − 120 t⁴ + 96 t⁵; side C: y = 2 − 40 τ³ + 120 τ⁴ − 96 τ⁵.
    t = np.linspace(0.0, 0.5, 11)
    x, xd, xdd = square_path(t)
    assert np.allclose(x[:, 0], 1.5)
    assert np.allclose(x[:, 1], 1.5 + 40 * t ** 3 - 120 * t ** 4 + 96 * t ** 5)
    assert np.allclose(xd[:, 1], 120 * t ** 2 - 480 * t ** 3 + 480 * t ** 4)
    assert np.allclose(xdd[:, 1], 240 * t - 1440 * t ** 2 + 1920 * t ** 3)
    x, _, _ = square_path(1.0 + t)
    assert np.allclose(x[:, 1], 2 - 40 * t ** 3 + 120 * t ** 4 - 96 * t ** 5)


def test_square_path_rests_at_the_vertices():
    times = [0.0, 0.5, 1.0, 1.5, 2.0]
    x, xd, xdd = square_path(times)
    assert np.allclose(x, list(SQUARE_VERTICES) + [SQUARE_VERTICES[0]])
    assert np.allclose(xd, 0.0) and np.allclose(xdd, 0.0)
    before, _, _ = square_path(np.array(times[1:4]) - 1e-9)
    after, _, _ = square_path(np.array(times[1:4]) + 1e-9)
    assert np.allclose(before, after, atol=1e-8)


def test_orientation_profile_passes_the_vertices():
    alphas = np.radians([10.0, 60.0, 45.0, 22.5, 18.0])
    a, ad, add = orientation_profile(alphas, [0.0, 0.5, 1.0, 1.5, 2.0])
    assert np.allclose(a, alphas) and np.allclose(ad, 0.0) and np.allclose(add, 0.0)


def test_time_grid_has_2001_samples():
    t = time_grid()
    assert len(t) == 2001 and t[0] == 0.0 and t[-1] == 2.0
    with pytest.raises(ValueError):
        time_grid(3e-3, 2.0)




def test_the_source_samples_the_two_seconds_of_the_square_every_millisecond():
    assert (SIDE_DURATION, PATH_DURATION, DT) == (0.5, 2.0, 1e-3)
    assert SQUARE_VERTICES == ((1.5, 1.5), (1.5, 2.0), (2.0, 2.0), (2.0, 1.5))


def test_the_quintic_is_held_before_and_after_its_interval():
    for t, expected in ((-0.3, 1.0), (1.2, 3.0)):
        p, v, a = quintic(1.0, 3.0, 0.7, t)
        assert (p, v, a) == (expected, 0.0, 0.0)


def test_each_side_at_mid_time_is_halfway_at_its_peak_speed():
    """Side midpoints in the order 1 → 2 → 3 → 4 → 1, at the quintic's peak speed 15/8 · 0.5 m / 0.5 s."""
    x, xd, xdd = square_path([0.25, 0.75, 1.25, 1.75])
    np.testing.assert_allclose(x, [[1.5, 1.75], [1.75, 2.0], [2.0, 1.75], [1.75, 1.5]], atol=1e-12)
    np.testing.assert_allclose(xd, 1.875 * np.array([[0, 1], [1, 0], [0, -1], [-1, 0]]), atol=1e-12)
    np.testing.assert_allclose(xdd, 0.0, atol=1e-9)


def test_the_path_is_held_at_vertex_1_outside_its_two_seconds():
    x, xd, xdd = square_path([-1.0, 3.0])
    np.testing.assert_allclose(x, [[1.5, 1.5], [1.5, 1.5]])
    assert np.all(xd == 0.0) and np.all(xdd == 0.0)


def test_the_orientation_follows_a_quintic_per_side_and_broadcasts_over_rows():
    alphas = np.radians([[0.0, 60.0, 45.0, 22.5, 18.0], [10.0, 20.0, 30.0, 40.0, 50.0]])
    a, ad, _ = orientation_profile(alphas, np.array([0.25, 1.25]))
    assert a.shape == (2, 2)
    np.testing.assert_allclose(a, np.radians([[30.0, 33.75], [15.0, 35.0]]), atol=1e-12)
    np.testing.assert_allclose(ad[1], 1.875 * np.radians([10.0, 10.0]) / 0.5, atol=1e-12)
    with pytest.raises(ValueError, match=r"^need 5 vertex orientations \(vertices 1, 2, 3, 4, 1\), got shape \(4,\)$"):
        orientation_profile(alphas[0, :4], [0.0])


def test_the_time_grid_of_another_step_and_its_refusals():
    np.testing.assert_array_equal(time_grid(0.1, 0.3), np.linspace(0.0, 0.3, 4))
    assert len(time_grid(1e-3, 0.1)) == 101
    for dt, duration in ((1e-3, 0.0), (1e-3, 0.0015), (0.5, 0.2)):
        with pytest.raises(ValueError, match=rf"^duration {duration} must be a positive multiple of dt {dt}$"):
            time_grid(dt, duration)
