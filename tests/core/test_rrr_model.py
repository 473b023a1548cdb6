"""Tests of the RRR arm model (arm_models.rrr.model): kinematics, dynamics and the plant integrator."""
import dataclasses
import math

import numpy as np
import pytest

from arm_models.rrr.model import (
    RrrParams,
    RrrPlant,
    coriolis,
    forward_dynamics,
    forward_kinematics,
    full_jacobian,
    full_jacobian_dot,
    gravity,
    inverse_dynamics,
    inverse_kinematics,
    joint_positions,
    kinetic_energy,
    mass_matrix,
    orientation_range,
    potential_energy,
    task_jacobian,
    task_jacobian_dot,
)

TEXTBOOK = RrrParams()
PUBLISHED = RrrParams(mass_matrix="published")
RNG = np.random.default_rng(20220405)


def random_states(n=20):
    q = RNG.uniform(-math.pi, math.pi, (n, 3))
    qd = RNG.uniform(-3.0, 3.0, (n, 3))
    return q, qd


# ----------------------------------------------------------------------------------------- parameters ---------


def test_params_are_table_2_and_immutable():
    assert TEXTBOOK.lengths == (1.0, 1.0, 1.0)
    assert TEXTBOOK.masses == (5.0, 2.0, 1.0)
    assert TEXTBOOK.com == (0.5, 0.5, 0.5)
    assert np.allclose(TEXTBOOK.inertias, (5 * 1.01 / 12, 2 * 1.01 / 12, 1.01 / 12))  # eq 33, as appendix F
    # Table 2 prints them truncated (not rounded) to two decimals: 0.168 shows as 0.16, 0.084 as 0.08.
    assert np.allclose(np.floor(np.array(TEXTBOOK.inertias) * 100) / 100, (0.42, 0.16, 0.08))
    with pytest.raises(dataclasses.FrozenInstanceError):
        TEXTBOOK.g = 1.0


@pytest.mark.parametrize("kwargs", [{"mass_matrix": "matlab"}, {"lengths": (1.0, -1.0, 1.0)},
                                    {"masses": (5.0, 2.0)}, {"thickness": -0.1}])
def test_params_reject_bad_values(kwargs):
    with pytest.raises(ValueError):
        RrrParams(**kwargs)


# ----------------------------------------------------------------------------------------- kinematics ---------


def test_forward_kinematics_of_a_known_pose():
    pose = forward_kinematics([math.pi / 2, -math.pi / 2, 0.0])
    assert np.allclose(pose, [2.0, 1.0, 0.0])
    points = joint_positions([math.pi / 2, -math.pi / 2, 0.0])
    assert np.allclose(points, [[0, 0], [0, 1], [1, 1], [2, 1]])


def test_inverse_kinematics_round_trip_from_poses():
    x = RNG.uniform(0.5, 2.2, 50)
    y = RNG.uniform(-1.0, 2.2, 50)
    for xi, yi in zip(x, y):
        lo, hi = orientation_range(xi, yi)
        alpha = RNG.uniform(lo, hi)
        q = inverse_kinematics(xi, yi, alpha)
        assert np.allclose(forward_kinematics(q), [xi, yi, alpha], atol=1e-9)
        assert 0.0 <= q[1] <= math.pi  # the elbow branch sin θ2 >= 0


def test_inverse_kinematics_round_trip_from_joints():
    q = np.column_stack([RNG.uniform(-3, 3, 50), RNG.uniform(0.05, 3.0, 50), RNG.uniform(-3, 3, 50)])
    pose = forward_kinematics(q)
    q_back = inverse_kinematics(pose[:, 0], pose[:, 1], pose[:, 2])
    wrap = np.angle(np.exp(1j * (q_back - q)))
    assert np.allclose(wrap, 0.0, atol=1e-9)


def test_orientation_range_at_vertex_1_is_the_published_bound():
    lo, hi = orientation_range(1.5, 1.5)
    # cos(α − 45°) >= (|p|² + l3² − (l1+l2)²) / (2 |p| l3) = 1.5 / (2 √4.5)
    half = math.degrees(math.acos(1.5 / (2 * math.sqrt(4.5))))
    assert math.degrees(lo) == pytest.approx(45 - half, abs=1e-9)
    assert math.degrees(lo) == pytest.approx(-24.295, abs=1e-3)
    assert math.degrees(hi) == pytest.approx(114.295, abs=1e-3)
    inverse_kinematics(1.5, 1.5, lo + 1e-12)  # the boundary itself is reachable (stretched arm)


def test_inverse_kinematics_unreachable_names_the_range():
    with pytest.raises(ValueError, match=r"-24\.295, 114\.295"):
        inverse_kinematics(1.5, 1.5, math.radians(-30.0))
    with pytest.raises(ValueError, match="reach"):
        inverse_kinematics(3.5, 0.5, 0.0)


def numeric_jacobian(q, h=1e-6):
    columns = [(forward_kinematics(q + h * e) - forward_kinematics(q - h * e)) / (2 * h) for e in np.eye(3)]
    return np.stack(columns, axis=-1)


def test_jacobians_match_finite_differences():
    q_all, _ = random_states(10)
    for q in q_all:
        numeric = numeric_jacobian(q)
        assert np.allclose(full_jacobian(q), numeric, atol=1e-8)
        assert np.allclose(task_jacobian(q), numeric[:2], atol=1e-8)


def test_jacobian_derivatives_match_finite_differences():
    q_all, qd_all = random_states(10)
    h = 1e-6
    for q, qd in zip(q_all, qd_all):
        numeric = (full_jacobian(q + h * qd) - full_jacobian(q - h * qd)) / (2 * h)
        assert np.allclose(full_jacobian_dot(q, qd), numeric, atol=1e-7)
        assert np.allclose(task_jacobian_dot(q, qd), numeric[:2], atol=1e-7)


def test_functions_broadcast_over_leading_axes():
    q, qd = random_states(6)
    q, qd = q.reshape(2, 3, 3), qd.reshape(2, 3, 3)
    assert mass_matrix(q).shape == (2, 3, 3, 3)
    assert task_jacobian_dot(q, qd).shape == (2, 3, 2, 3)
    assert np.allclose(coriolis(q, qd)[1, 2], coriolis(q[1, 2], qd[1, 2]))
    assert np.allclose(gravity(q)[0, 1], gravity(q[0, 1]))


# ----------------------------------------------------------------------------------------- dynamics -----------


@pytest.mark.parametrize("params", [TEXTBOOK, PUBLISHED], ids=["textbook", "published"])
def test_mass_matrix_is_symmetric_positive_definite(params):
    q, _ = random_states(200)
    inertia = mass_matrix(q, params)
    assert np.allclose(inertia, np.swapaxes(inertia, -1, -2))
    assert np.min(np.linalg.eigvalsh(inertia)) > 0.0


def test_published_mass_matrix_counts_m3_twice_in_m11_only():
    q, _ = random_states(20)
    difference = mass_matrix(q, PUBLISHED) - mass_matrix(q, TEXTBOOK)
    # m2 (... + m3 |r_c3|²) instead of m3 |r_c3|²: (m2 − 1) m3 |r_c3|² extra, r_c3 the position of link 3's CoM.
    r_c3 = forward_kinematics(q)[:, :2] - 0.5 * np.column_stack([np.cos(q.sum(1)), np.sin(q.sum(1))])
    assert np.allclose(difference[:, 0, 0], (2.0 - 1.0) * 1.0 * np.sum(r_c3 ** 2, axis=1))
    difference[:, 0, 0] = 0.0
    assert np.allclose(difference, 0.0)


def test_mass_matrix_is_the_kinetic_energy_of_the_bars():
    # Independent check: K = Σ ½ m_i |v_ci|² + ½ I_i ω_i² from the link kinematics.
    q_all, qd_all = random_states(10)
    lengths, com = np.array(TEXTBOOK.lengths), np.array(TEXTBOOK.com)
    for q, qd in zip(q_all, qd_all):
        phi, omega = np.cumsum(q), np.cumsum(qd)
        energy, joint_velocity = 0.0, np.zeros(2)
        for i in range(3):
            direction_rate = omega[i] * np.array([-math.sin(phi[i]), math.cos(phi[i])])
            v_com = joint_velocity + com[i] * direction_rate
            energy += 0.5 * TEXTBOOK.masses[i] * v_com @ v_com + 0.5 * TEXTBOOK.inertias[i] * omega[i] ** 2
            joint_velocity = joint_velocity + lengths[i] * direction_rate
        assert kinetic_energy(q, qd) == pytest.approx(energy, rel=1e-12)


def test_coriolis_is_the_christoffel_vector_of_the_textbook_mass_matrix():
    q_all, qd_all = random_states(10)
    h = 1e-6
    for q, qd in zip(q_all, qd_all):
        dm = np.stack([(mass_matrix(q + h * e) - mass_matrix(q - h * e)) / (2 * h) for e in np.eye(3)], axis=-1)
        # c_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k
        expected = np.einsum("ijk,j,k->i", dm, qd, qd) - 0.5 * np.einsum("jki,j,k->i", dm, qd, qd)
        assert np.allclose(coriolis(q, qd), expected, atol=1e-7)


def test_gravity_is_the_gradient_of_the_potential_energy():
    q_all, _ = random_states(10)
    h = 1e-6
    for q in q_all:
        numeric = [(potential_energy(q + h * e) - potential_energy(q - h * e)) / (2 * h) for e in np.eye(3)]
        assert np.allclose(gravity(q), numeric, atol=1e-7)


def test_gravity_of_the_horizontal_arm():
    # All links along +x: joint 1 carries every weight at its lever arm.
    g = gravity([0.0, 0.0, 0.0])
    assert g[2] == pytest.approx(9.81 * 1 * 0.5)
    assert g[1] == pytest.approx(9.81 * (2 * 0.5 + 1 * 1.5))
    assert g[0] == pytest.approx(9.81 * (5 * 0.5 + 2 * 1.5 + 1 * 2.5))


@pytest.mark.parametrize("params", [TEXTBOOK, PUBLISHED], ids=["textbook", "published"])
def test_forward_and_inverse_dynamics_are_inverse(params):
    q, qd = random_states(20)
    qdd = RNG.normal(size=(20, 3))
    tau = inverse_dynamics(q, qd, qdd, params)
    assert np.allclose(forward_dynamics(q, qd, tau, params), qdd, atol=1e-10)


# ----------------------------------------------------------------------------------------- plant --------------


def test_plant_interface():
    plant = RrrPlant()
    assert plant.joint_names == ("joint1", "joint2", "joint3")
    assert plant.n_inputs == 3
    x0 = plant.initial_state([0.1, 0.2, 0.3])
    assert x0.shape == (6,) and np.allclose(x0[3:], 0.0)
    derivative = plant.derivative(x0, gravity(x0[:3]))
    assert np.allclose(derivative, 0.0, atol=1e-12)  # holding gravity keeps the arm at rest
    assert np.allclose(plant.step(x0, gravity(x0[:3]), 0.01), x0, atol=1e-12)


def test_energy_is_conserved_with_zero_torque_and_no_friction():
    """Free swing for 0.5 s from a moving start (E ≈ 21 J): the default RK4 (4 sub-steps per ms) keeps
    |E(t) − E(0)| below 1e-8 J (observed ~1e-10 J; with one sub-step per ms it is ~6e-8 J over 2 s)."""
    plant = RrrPlant()
    x0 = plant.initial_state([0.3, -0.5, 0.8], [1.0, -0.5, 2.0])
    x, energy0, drift = x0, plant.energy(x0), 0.0
    for _ in range(500):
        x = plant.step(x, np.zeros(3), 1e-3)
        drift = max(drift, abs(plant.energy(x) - energy0))
    assert drift < 1e-8
    assert np.max(np.abs(x[:3] - x0[:3])) > 0.1  # it really moved


def test_constant_torque_work_equals_energy_change():
    """With τ constant and no friction, ΔE = τᵀ Δq exactly (the work of a constant torque)."""
    plant = RrrPlant()
    tau = np.array([60.0, 15.0, 2.0])
    x0 = plant.initial_state([0.2, 0.4, -0.3])
    x = x0
    for _ in range(250):
        x = plant.step(x, tau, 2e-3)
    assert plant.energy(x) - plant.energy(x0) == pytest.approx(tau @ (x[:3] - x0[:3]), abs=1e-7)


def test_friction_dissipates():
    plant = RrrPlant(friction=(0.5, 0.5, 0.5), max_substep=1e-3)
    x = plant.initial_state([0.0, 0.5, 0.5], [0.0, 2.0, -1.0])
    energies = [plant.energy(x)]
    for _ in range(200):
        x = plant.step(x, np.zeros(3), 5e-3)
        energies.append(plant.energy(x))
    assert np.all(np.diff(energies) <= 1e-12)
    assert energies[-1] < energies[0] - 1.0


def test_step_does_not_depend_on_how_dt_is_split():
    plant = RrrPlant()
    x0 = plant.initial_state([0.3, 1.0, -0.4], [0.5, 0.0, -1.0])
    tau = np.array([20.0, 5.0, 1.0])
    once = plant.step(x0, tau, 0.02)
    in_steps = x0
    for _ in range(20):
        in_steps = plant.step(in_steps, tau, 1e-3)
    assert np.allclose(once, in_steps, atol=1e-9)
    assert np.array_equal(plant.step(x0, tau, 0.0), x0)
    with pytest.raises(ValueError):
        plant.step(x0, tau, -1e-3)
