"""Tests of the RRR arm model (arm_rrr.model): kinematics, dynamics and the plant integrator."""
import dataclasses
import math

import numpy as np
import pytest

from arm_rrr.model import (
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
# Table 2's unit lengths and m3 = 1 cannot tell l·x from x/l or m3·x from x: every law is also checked on this arm.
OTHER = RrrParams(lengths=(0.9, 0.6, 0.4), thickness=0.05, masses=(3.0, 1.5, 0.7), g=9.7)
ARMS = pytest.mark.parametrize("params", [TEXTBOOK, OTHER], ids=["table2", "other"])
RNG = np.random.default_rng(20220405)


def random_states(n=20):
    q = RNG.uniform(-math.pi, math.pi, (n, 3))
    qd = RNG.uniform(-3.0, 3.0, (n, 3))
    return q, qd


# ----------------------------------------------------------------------------------------- parameters ---------


def test_params_are_table_2_and_immutable():
    assert TEXTBOOK.lengths == (1.0, 1.0, 1.0)
    assert TEXTBOOK.masses == (5.0, 2.0, 1.0)
    assert TEXTBOOK.g == 9.81
    assert TEXTBOOK.com == (0.5, 0.5, 0.5)
    assert np.allclose(TEXTBOOK.inertias, (5 * 1.01 / 12, 2 * 1.01 / 12, 1.01 / 12))  # eq 33, as appendix F
    # Table 2 prints them truncated (not rounded) to two decimals: 0.168 shows as 0.16, 0.084 as 0.08.
    assert np.allclose(np.floor(np.array(TEXTBOOK.inertias) * 100) / 100, (0.42, 0.16, 0.08))
    with pytest.raises(dataclasses.FrozenInstanceError):
        TEXTBOOK.g = 1.0


@pytest.mark.parametrize("kwargs", [{"mass_matrix": "matlab"}, {"lengths": (1.0, -1.0, 1.0)},
                                    {"lengths": (1.0, 0.0, 1.0)}, {"lengths": (1.0, 1.0)},
                                    {"masses": (5.0, 2.0)}, {"masses": (5.0, 0.0, 1.0)}, {"thickness": -0.1}])
def test_params_reject_bad_values_naming_the_field_the_range_and_the_value(kwargs):
    (field, value), = kwargs.items()
    with pytest.raises(ValueError) as error:
        RrrParams(**kwargs)
    message = str(error.value)
    assert message.startswith(f"{field} must be ") and message.endswith(f"got {value!r}"), message


def test_params_accept_a_bar_without_thickness():
    thin = RrrParams(thickness=0.0)
    assert thin.inertias == pytest.approx((5 / 12, 2 / 12, 1 / 12))   # eq 33 with b = 0: m l² / 12


def test_params_hold_sequences_as_tuples_of_floats_so_equal_arms_are_one_cache_key():
    same = RrrParams(lengths=[0.9, 0.6, 0.4], thickness=0.05, masses=np.array([3.0, 1.5, 0.7]), g=9.7)
    assert same.lengths == (0.9, 0.6, 0.4) and same.masses == (3.0, 1.5, 0.7)
    assert same == OTHER and hash(same) == hash(OTHER)


def test_derived_lengths_and_inertias_of_an_arm_with_unequal_links():
    assert OTHER.com == pytest.approx((0.45, 0.3, 0.2))
    assert OTHER.inertias == pytest.approx([m * (l ** 2 + 0.05 ** 2) / 12 for m, l in zip((3.0, 1.5, 0.7),
                                                                                          (0.9, 0.6, 0.4))])
    assert OTHER.wrist_range == pytest.approx((0.3, 1.5))


# ----------------------------------------------------------------------------------------- kinematics ---------


@ARMS
def test_forward_kinematics_of_a_known_pose(params):
    # Link 1 straight up, links 2 and 3 along +x.
    l1, l2, l3 = params.lengths
    pose = forward_kinematics([math.pi / 2, -math.pi / 2, 0.0], params)
    assert np.allclose(pose, [l2 + l3, l1, 0.0])
    points = joint_positions([math.pi / 2, -math.pi / 2, 0.0], params)
    assert np.allclose(points, [[0, 0], [0, l1], [l2, l1], [l2 + l3, l1]])


def test_inverse_kinematics_round_trip_from_poses():
    x = RNG.uniform(0.5, 2.2, 50)
    y = RNG.uniform(-1.0, 2.2, 50)
    for xi, yi in zip(x, y):
        lo, hi = orientation_range(xi, yi)
        alpha = RNG.uniform(lo, hi)
        q = inverse_kinematics(xi, yi, alpha)
        assert np.allclose(forward_kinematics(q), [xi, yi, alpha], atol=1e-9)
        assert 0.0 <= q[1] <= math.pi  # the elbow branch sin θ2 >= 0


@ARMS
def test_inverse_kinematics_round_trip_from_joints(params):
    q = np.column_stack([RNG.uniform(-3, 3, 50), RNG.uniform(0.05, 3.0, 50), RNG.uniform(-3, 3, 50)])
    pose = forward_kinematics(q, params)
    q_back = inverse_kinematics(pose[:, 0], pose[:, 1], pose[:, 2], params)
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


@ARMS
def test_orientation_range_ends_where_the_wrist_is_at_full_stretch(params):
    l1, l2, l3 = params.lengths
    reach = l1 + l2 + l3
    for _ in range(20):
        rho, phi = RNG.uniform(l1 + l2 - l3 + 0.01, reach - 0.01), RNG.uniform(-math.pi, math.pi)
        x, y = rho * math.cos(phi), rho * math.sin(phi)
        for alpha in orientation_range(x, y, params):
            wrist = np.array([x - l3 * math.cos(alpha), y - l3 * math.sin(alpha)])
            assert np.linalg.norm(wrist) == pytest.approx(l1 + l2, rel=1e-12)
            assert np.allclose(forward_kinematics(inverse_kinematics(x, y, alpha, params), params), [x, y, alpha],
                               atol=1e-6)


@ARMS
def test_inverse_kinematics_of_a_stretched_and_a_folded_elbow(params):
    # θ2 = 0 and π put the wrist on the boundaries |w| = l1 + l2 and |l1 − l2|, where rounding may put cos θ2
    # just beyond ±1: the pose is still reachable, with θ2 = 0 or π.
    l1, l2, l3 = params.lengths
    q = np.column_stack([RNG.uniform(-3, 3, 100), np.repeat([0.0, math.pi], 50), RNG.uniform(-3, 3, 100)])
    pose = forward_kinematics(q, params)
    q_back = inverse_kinematics(pose[:, 0], pose[:, 1], pose[:, 2], params)
    assert np.allclose(forward_kinematics(q_back, params), pose, atol=1e-7)
    assert np.allclose(q_back[:, 1], q[:, 1], atol=1e-6)
    for wrist, elbow in ((l1 + l2, 0.0), (abs(l1 - l2), math.pi)):
        for nudge in (1 - 1e-14, 1 + 1e-14):   # a rounding error's width inside and outside the boundary
            q_edge = inverse_kinematics(l3 + wrist * nudge, 0.0, 0.0, params)
            assert q_edge[1] == pytest.approx(elbow, abs=1e-6)


def test_orientation_range_is_a_full_turn_where_the_wrist_circle_lies_inside_the_reach():
    # |p| ≤ l1 + l2 − l3: every orientation puts the wrist within reach, so the range is the full turn around φ.
    phi = math.atan2(0.3, 0.5)
    assert orientation_range(0.5, 0.3) == pytest.approx((phi - math.pi, phi + math.pi))
    assert orientation_range(0.0, 0.0) == pytest.approx((-math.pi, math.pi))   # at the base, φ is undefined
    for x, y in ((0.5, 0.3), (0.0, 0.0)):
        for alpha in np.linspace(-3.0, 3.0, 7):
            assert np.allclose(forward_kinematics(inverse_kinematics(x, y, alpha)), [x, y, alpha], atol=1e-9)


def test_orientation_range_at_the_base_of_an_arm_whose_wrist_cannot_reach_it():
    # l3 < |l1 − l2|: the hand cannot be at the base in any orientation.
    short_hand = RrrParams(lengths=(1.0, 0.3, 0.2))
    with pytest.raises(ValueError, match=r"^position \(0\.0, 0\.0\) is unreachable for any orientation$"):
        orientation_range(0.0, 0.0, short_hand)
    with pytest.raises(ValueError, match="unreachable"):
        inverse_kinematics(0.0, 0.0, 0.0, short_hand)


@pytest.mark.parametrize("lengths", [(1.0, 0.75, 0.25), (0.5, 0.25, 0.75)], ids=["l3=|l1-l2|", "l3=l1+l2"])
def test_the_base_is_reachable_when_the_hand_just_reaches_back_to_it(lengths):
    # The wrist must lie at distance l3 from the base: on the inner (folded) or outer (stretched) boundary here.
    params = RrrParams(lengths=lengths)
    assert orientation_range(0.0, 0.0, params) == (-math.pi, math.pi)
    q = inverse_kinematics(0.0, 0.0, 0.5, params)
    assert np.allclose(forward_kinematics(q, params), [0.0, 0.0, 0.5], atol=1e-12)


def test_at_full_reach_the_only_orientation_points_outward():
    assert orientation_range(3.0, 0.0) == (0.0, 0.0)   # |p| = l1 + l2 + l3: the arm stretched along +x
    assert np.allclose(inverse_kinematics(3.0, 0.0, 0.0), 0.0)


def test_orientation_range_beyond_the_reach_names_the_reach():
    with pytest.raises(ValueError, match=r"distance 3\.5000 m exceeds the arm reach 3\.0000 m"):
        orientation_range(3.5, 0.0)


def test_inverse_kinematics_unreachable_names_the_range():
    with pytest.raises(ValueError, match=r"; at \(1\.5, 1\.5\) the reachable orientations are alpha in "
                                         r"\[-24\.295, 114\.295\] deg$"):
        inverse_kinematics(1.5, 1.5, math.radians(-30.0))
    with pytest.raises(ValueError, match="reach"):
        inverse_kinematics(3.5, 0.5, 0.0)


def test_inverse_kinematics_of_many_poses_names_the_first_unreachable_one():
    with pytest.raises(ValueError, match=r"^pose \(x=3\.5, y=0\.5, alpha=0\.000 deg\) is unreachable: "
                                         r"wrist distance 2\.5495 m is outside \[0, 2\] m; "):
        inverse_kinematics([1.0, 3.5, 4.0], [0.5, 0.5, 0.5], [0.0, 0.0, 0.0])


def numeric_jacobian(q, params, h=1e-6):
    columns = [(forward_kinematics(q + h * e, params) - forward_kinematics(q - h * e, params)) / (2 * h)
               for e in np.eye(3)]
    return np.stack(columns, axis=-1)


@ARMS
def test_jacobians_match_finite_differences(params):
    q_all, _ = random_states(10)
    for q in q_all:
        numeric = numeric_jacobian(q, params)
        assert np.allclose(full_jacobian(q, params), numeric, atol=1e-8)
        assert np.allclose(task_jacobian(q, params), numeric[:2], atol=1e-8)


@ARMS
def test_jacobian_derivatives_match_finite_differences(params):
    q_all, qd_all = random_states(10)
    h = 1e-6
    for q, qd in zip(q_all, qd_all):
        numeric = (full_jacobian(q + h * qd, params) - full_jacobian(q - h * qd, params)) / (2 * h)
        assert np.allclose(full_jacobian_dot(q, qd, params), numeric, atol=1e-7)
        assert np.allclose(task_jacobian_dot(q, qd, params), numeric[:2], atol=1e-7)


def test_functions_broadcast_over_leading_axes():
    q, qd = random_states(6)
    q, qd = q.reshape(2, 3, 3), qd.reshape(2, 3, 3)
    assert mass_matrix(q).shape == (2, 3, 3, 3)
    assert task_jacobian_dot(q, qd).shape == (2, 3, 2, 3)
    assert np.allclose(coriolis(q, qd)[1, 2], coriolis(q[1, 2], qd[1, 2]))
    assert np.allclose(gravity(q)[0, 1], gravity(q[0, 1]))
    assert np.allclose(full_jacobian(q)[1, 1], full_jacobian(q[1, 1]))
    assert np.allclose(full_jacobian_dot(q, qd)[0, 2], full_jacobian_dot(q[0, 2], qd[0, 2]))
    assert joint_positions(q).shape == (2, 3, 4, 2)
    assert np.array_equal(joint_positions(q)[1, 0], joint_positions(q[1, 0]))
    assert np.allclose(mass_matrix(q)[0, 2], mass_matrix(q[0, 2]))


# ----------------------------------------------------------------------------------------- dynamics -----------


@pytest.mark.parametrize("params", [TEXTBOOK, PUBLISHED], ids=["textbook", "published"])
def test_mass_matrix_is_symmetric_positive_definite(params):
    q, _ = random_states(200)
    inertia = mass_matrix(q, params)
    assert np.allclose(inertia, np.swapaxes(inertia, -1, -2))
    assert np.min(np.linalg.eigvalsh(inertia)) > 0.0


@ARMS
def test_published_mass_matrix_counts_m3_twice_in_m11_only(params):
    q, _ = random_states(20)
    published = dataclasses.replace(params, mass_matrix="published")
    difference = mass_matrix(q, published) - mass_matrix(q, params)
    # m2 (... + m3 |r_c3|²) instead of m3 |r_c3|²: (m2 − 1) m3 |r_c3|² extra, r_c3 the position of link 3's CoM.
    lc3 = params.lengths[2] / 2
    r_c3 = forward_kinematics(q, params)[:, :2] - lc3 * np.column_stack([np.cos(q.sum(1)), np.sin(q.sum(1))])
    m2, m3 = params.masses[1:]
    assert np.allclose(difference[:, 0, 0], (m2 - 1.0) * m3 * np.sum(r_c3 ** 2, axis=1))
    difference[:, 0, 0] = 0.0
    assert np.allclose(difference, 0.0)


@ARMS
def test_mass_matrix_is_the_kinetic_energy_of_the_bars(params):
    # Independent check: K = Σ ½ m_i |v_ci|² + ½ I_i ω_i² from the link kinematics, I_i of eq 33.
    q_all, qd_all = random_states(10)
    lengths, com = np.array(params.lengths), np.array(params.lengths) / 2
    inertias = [m * (length ** 2 + params.thickness ** 2) / 12 for m, length in zip(params.masses, lengths)]
    for q, qd in zip(q_all, qd_all):
        phi, omega = np.cumsum(q), np.cumsum(qd)
        energy, joint_velocity = 0.0, np.zeros(2)
        for i in range(3):
            direction_rate = omega[i] * np.array([-math.sin(phi[i]), math.cos(phi[i])])
            v_com = joint_velocity + com[i] * direction_rate
            energy += 0.5 * params.masses[i] * v_com @ v_com + 0.5 * inertias[i] * omega[i] ** 2
            joint_velocity = joint_velocity + lengths[i] * direction_rate
        assert kinetic_energy(q, qd, params) == pytest.approx(energy, rel=1e-12)


@ARMS
def test_coriolis_is_the_christoffel_vector_of_the_textbook_mass_matrix(params):
    q_all, qd_all = random_states(10)
    h = 1e-6
    for q, qd in zip(q_all, qd_all):
        dm = np.stack([(mass_matrix(q + h * e, params) - mass_matrix(q - h * e, params)) / (2 * h)
                       for e in np.eye(3)], axis=-1)
        # c_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k
        expected = np.einsum("ijk,j,k->i", dm, qd, qd) - 0.5 * np.einsum("jki,j,k->i", dm, qd, qd)
        assert np.allclose(coriolis(q, qd, params), expected, atol=1e-7)


@ARMS
def test_gravity_is_the_gradient_of_the_potential_energy(params):
    q_all, _ = random_states(10)
    h = 1e-6
    for q in q_all:
        numeric = [(potential_energy(q + h * e, params) - potential_energy(q - h * e, params)) / (2 * h)
                   for e in np.eye(3)]
        assert np.allclose(gravity(q, params), numeric, atol=1e-7)


@ARMS
def test_gravity_and_potential_of_the_horizontal_and_the_upright_arm(params):
    # All links along +x: joint j carries the weight of every link from j on, at its lever arm from joint j.
    l1, l2, l3 = params.lengths
    m1, m2, m3 = params.masses
    g = gravity([0.0, 0.0, 0.0], params)
    assert g[2] == pytest.approx(params.g * m3 * l3 / 2)
    assert g[1] == pytest.approx(params.g * (m2 * l2 / 2 + m3 * (l2 + l3 / 2)))
    assert g[0] == pytest.approx(params.g * (m1 * l1 / 2 + m2 * (l1 + l2 / 2) + m3 * (l1 + l2 + l3 / 2)))
    assert potential_energy([0.0, 0.0, 0.0], params) == pytest.approx(0.0, abs=1e-12)   # at the base height
    # Straight up: each centre of mass as high above the base as it reached out horizontally, and no torque.
    upright = [math.pi / 2, 0.0, 0.0]
    assert potential_energy(upright, params) == pytest.approx(g[0])
    assert np.allclose(gravity(upright, params), 0.0, atol=1e-12)


@pytest.mark.parametrize("params", [TEXTBOOK, PUBLISHED, OTHER], ids=["textbook", "published", "other"])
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


@pytest.mark.parametrize("kwargs", [{"max_substep": 0.0}, {"friction": (0.5, -0.1, 0.0)}, {"friction": (0.5, 0.5)}])
def test_plant_rejects_bad_settings_naming_them(kwargs):
    (field, _), = kwargs.items()
    with pytest.raises(ValueError, match=f"^{field} must be "):
        RrrPlant(**kwargs)


def test_friction_is_a_viscous_torque_against_each_joint_velocity():
    friction = np.array([0.5, 0.2, 0.1])
    x = RrrPlant().initial_state([0.3, -0.4, 0.9], [1.0, -2.0, 0.5])
    tau = np.array([10.0, -3.0, 1.0])
    with_friction = RrrPlant(friction=friction).derivative(x, tau)
    assert np.allclose(with_friction, RrrPlant().derivative(x, tau - friction * x[3:]), rtol=1e-14, atol=0)
    assert np.array_equal(with_friction[:3], x[3:])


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
    with pytest.raises(ValueError, match="^dt must be >= 0"):
        plant.step(x0, tau, -1e-3)


@pytest.mark.parametrize("dt, max_substep, n", [(1e-3, None, 4), (1e-3, 3e-4, 4), (1e-3, 1e-3, 1),
                                                (2e-3, 1e-3, 2), (1e-3, 5e-3, 1), (1.0, 0.05, 20)])
def test_step_is_ceil_dt_over_max_substep_equal_rk4_steps(dt, max_substep, n):
    """None: the default max_substep, 0.25 ms (4 sub-steps per 1 ms)."""
    plant = RrrPlant() if max_substep is None else RrrPlant(max_substep=max_substep)
    x0 = plant.initial_state([0.3, 1.0, -0.4], [0.5, 0.0, -1.0])
    tau = np.array([20.0, 5.0, 1.0])
    one_substep = RrrPlant(max_substep=10.0)
    x = x0
    for _ in range(n):
        x = one_substep.step(x, tau, dt / n)
    assert np.array_equal(plant.step(x0, tau, dt), x)
