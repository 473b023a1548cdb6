"""arm_rrr.planning.torque_metrics: Table 4's E and ‖τ_i‖∞ (eq 60) and case 3's weighted mean."""
import numpy as np
import pytest

from arm_rrr.model import RrrParams, mass_matrix
from arm_rrr.planning.planner import simulate_local
from arm_rrr.planning.torque_metrics import torque_metrics, weighted_torque_metric

TEXTBOOK = RrrParams()


def test_torque_metrics_of_a_trajectory():
    trajectory = simulate_local("local_weighted", 0.0, 0.0, TEXTBOOK, duration=0.1)
    energy, peaks = torque_metrics(trajectory.tau)
    assert energy == pytest.approx(np.mean(np.linalg.norm(trajectory.tau, axis=1)))
    assert np.allclose(peaks, np.abs(trajectory.tau).max(axis=0))


def test_the_metrics_of_torques_by_hand_over_a_batch():
    tau = np.array([[[3.0, 4.0, 0.0], [0.0, -5.0, 12.0]],
                    [[1.0, 0.0, 0.0], [0.0, 0.0, -2.0]]])            # norms 5, 13 and 1, 2
    energy, peaks = torque_metrics(tau)
    np.testing.assert_allclose(energy, [9.0, 1.5])
    np.testing.assert_allclose(peaks, [[3.0, 5.0, 12.0], [1.0, 0.0, 2.0]])


def test_the_weighted_metric_is_the_mean_of_the_inverse_inertia_norm():
    rng = np.random.default_rng(7)
    q, tau = rng.uniform(-2.0, 2.0, (2, 5, 3)), rng.normal(size=(2, 5, 3)) * 20.0
    expected = [np.mean([np.sqrt(t @ np.linalg.inv(mass_matrix(qi, TEXTBOOK)) @ t) for qi, t in zip(q[s], tau[s])])
                for s in range(2)]
    np.testing.assert_allclose(weighted_torque_metric(q, tau, TEXTBOOK), expected, rtol=1e-12)
    other = RrrParams(masses=(3.0, 1.0, 0.5))
    assert not np.allclose(weighted_torque_metric(q, tau, other), expected)


def test_no_torque_weighs_nothing():
    assert weighted_torque_metric(np.zeros((4, 3)), np.zeros((4, 3))) == 0.0
