"""arm_rrr.planning.planner: one resolution's trajectory with every input given, as the reference node plans it."""
import math

import numpy as np
import pytest

from arm_rrr.model import RrrParams, forward_kinematics, inverse_kinematics
from arm_rrr.planning.planner import plan, simulate_local, simulate_square, trajectory_from_config
from arm_rrr.planning.square_task import time_grid
from arm_rrr.planning.table4_cases import case5_vertex_alphas

TEXTBOOK = RrrParams()
PUBLISHED = RrrParams(mass_matrix="published")
LATER = np.radians([60.0, 45.0, 22.5, 18.0])


@pytest.mark.parametrize("method", ["local_weighted", "local_unweighted"])
def test_local_plans_start_at_rest_on_vertex_1_at_alpha_1a(method):
    alpha = math.radians(20.0)
    tr = simulate_local(method, 0.3, alpha, TEXTBOOK, duration=0.05)
    assert np.array_equal(tr.t, time_grid(1e-3, 0.05)) and len(tr.t) == 51
    assert np.array_equal(tr.q[0], inverse_kinematics(1.5, 1.5, alpha))
    assert np.array_equal(tr.qd[0], np.zeros(3))
    assert np.allclose(forward_kinematics(tr.q[0]), [1.5, 1.5, alpha], atol=1e-12)


def test_the_two_local_methods_and_the_gravity_weight_plan_differently():
    a = simulate_local("local_weighted", 0.0, 0.0, TEXTBOOK, duration=0.05)
    b = simulate_local("local_unweighted", 0.0, 0.0, TEXTBOOK, duration=0.05)
    c = simulate_local("local_weighted", 1.0, 0.0, TEXTBOOK, duration=0.05)
    assert not np.allclose(a.qdd, b.qdd) and not np.allclose(a.qdd, c.qdd)


def test_the_time_grid_follows_dt_and_duration():
    tr = simulate_local("local_weighted", 0.0, 0.0, TEXTBOOK, dt=2e-3, duration=0.1)
    assert np.array_equal(tr.t, np.linspace(0.0, 0.1, 51))
    sq = simulate_square(case5_vertex_alphas(0.0), TEXTBOOK, dt=2e-3, duration=0.1)
    assert np.array_equal(sq.t, tr.t)


@pytest.mark.parametrize("k", [-0.1, 1.1])
def test_a_gravity_weight_outside_0_1_is_refused(k):
    with pytest.raises(ValueError, match=rf"^k must lie in \[0, 1\], got {k}$"):
        simulate_local("local_weighted", k, 0.0, TEXTBOOK, duration=0.01)


@pytest.mark.parametrize("k", [0.0, 1.0])
def test_the_ends_of_the_gravity_weight_are_accepted(k):
    assert np.all(np.isfinite(simulate_local("local_weighted", k, 0.0, TEXTBOOK, duration=0.01).tau))


def test_an_unreachable_start_names_the_reachable_range():
    with pytest.raises(ValueError, match=r"-24\.295, 114\.295"):
        simulate_local("local_unweighted", 0.0, math.radians(120.0))
    with pytest.raises(ValueError, match=r"-24\.295, 114\.295"):
        simulate_square(case5_vertex_alphas(math.radians(-30.0)))


def test_square_plans_start_on_vertex_1_at_the_first_vertex_orientation():
    alphas = case5_vertex_alphas(math.radians(15.0))
    tr = simulate_square(alphas, TEXTBOOK, duration=0.05)
    assert np.array_equal(tr.q[0], inverse_kinematics(1.5, 1.5, alphas[0]))
    assert np.allclose(tr.qd[0], 0.0, atol=1e-12)   # the orientation's quintic starts at rest too
    with pytest.raises(ValueError):
        simulate_square(alphas[:4])


@pytest.mark.parametrize("method", ["local_weighted", "local_unweighted"])
def test_plan_of_a_local_method_is_its_local_resolution_bit_for_bit(method):
    planned = plan(method, 0.4, 0.1, LATER, PUBLISHED, duration=0.05)
    direct = simulate_local(method, 0.4, 0.1, PUBLISHED, duration=0.05)
    assert np.array_equal(planned.tau, direct.tau) and np.array_equal(planned.q, direct.q)


@pytest.mark.parametrize("method", ["global_weighted", "global_unweighted", "nonredundant"])
def test_plan_of_a_square_method_prescribes_alpha_1a_then_the_later_vertices(method):
    planned = plan(method, 0.9, 0.1, LATER, PUBLISHED, duration=0.05)
    direct = simulate_square(np.concatenate([[0.1], LATER]), PUBLISHED, duration=0.05)
    assert np.array_equal(planned.tau, direct.tau) and np.array_equal(planned.q, direct.q)


def test_plan_refuses_an_unknown_method_naming_the_methods():
    with pytest.raises(ValueError, match=r"^method must be one of \('local_weighted', 'local_unweighted', "
                                         r"'global_weighted', 'global_unweighted', 'nonredundant'\), got 'fast'$"):
        plan("fast", 0.0, 0.0, LATER)


def test_a_reference_configuration_plans_with_its_arm_mass_matrix_and_grid():
    config = {"method": "local_weighted", "k": 0.2, "alpha_1a": 0.3, "later_alphas": list(LATER),
              "mass_matrix": "published", "lengths": [1.0, 0.9, 0.8], "masses": [4.0, 2.5, 1.5],
              "thickness": 0.05, "g": 9.7, "Ts": 2e-3, "duration": 0.04}
    arm = RrrParams(lengths=(1.0, 0.9, 0.8), masses=(4.0, 2.5, 1.5), thickness=0.05, g=9.7,
                    mass_matrix="published")
    expected = simulate_local("local_weighted", 0.2, 0.3, arm, dt=2e-3, duration=0.04)
    got = trajectory_from_config(config)
    assert np.array_equal(got.tau, expected.tau) and np.array_equal(got.t, expected.t)
    textbook = trajectory_from_config({**config, "mass_matrix": "textbook"})
    assert not np.allclose(textbook.tau, expected.tau)
