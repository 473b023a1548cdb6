"""Tests of the RRR square task, redundancy resolution, Table 4 reproduction and computed torque."""
import json
import math

import numpy as np
import pytest

from arm_control.rrr.computed_torque import ComputedTorquePD
from arm_control.rrr.planning import (
    INFEASIBLE_COST,
    SQUARE_VERTICES,
    TABLE4_CASES,
    TABLE4_PUBLISHED,
    CACHE_FILE,
    OptimiserSettings,
    PlannedTrajectory,
    case5_vertex_alphas,
    local_acceleration,
    local_objective,
    orientation_profile,
    quintic,
    run_case,
    simulate_local,
    simulate_square,
    square_objective,
    square_path,
    time_grid,
    torque_metrics,
)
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
    mass_matrix,
    task_jacobian,
    task_jacobian_dot,
)

TEXTBOOK = RrrParams()
PUBLISHED = RrrParams(mass_matrix="published")


@pytest.fixture(scope="module")
def published_runs():
    return {name: run_case(name, PUBLISHED) for name in ("1a", "2a", "5a")}


@pytest.fixture(scope="module")
def textbook_1a():
    return run_case("1a", TEXTBOOK)


# ----------------------------------------------------------------------------------------- task ---------------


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
    assert np.allclose(case5_vertex_alphas(0.0), np.radians([0.0, 60.0, 45.0, 22.5, 18.0]))


def test_time_grid_has_2001_samples():
    t = time_grid()
    assert len(t) == 2001 and t[0] == 0.0 and t[-1] == 2.0
    with pytest.raises(ValueError):
        time_grid(3e-3, 2.0)


# ----------------------------------------------------------------------------------------- resolution ---------


@pytest.mark.parametrize("method", ["local_weighted", "local_unweighted"])
@pytest.mark.parametrize("k", [0.0, 0.7])
def test_local_solution_satisfies_the_task_constraint(method, k):
    """The stored samples satisfy J q̈ + J̇ q̇ = ẍ_ref to 1e-9 along the run (first 1.2 s: three sides)."""
    trajectory = simulate_local(method, k, math.radians(10.0), TEXTBOOK, duration=1.2)
    _, _, xdd = square_path(trajectory.t)
    q, qd, qdd = trajectory.q, trajectory.qd, trajectory.qdd
    residual = (task_jacobian(q) @ qdd[..., None])[..., 0] + (task_jacobian_dot(q, qd) @ qd[..., None])[..., 0]
    assert np.max(np.abs(residual - xdd)) < 1e-9


def test_square_solution_satisfies_the_full_constraint():
    alphas = case5_vertex_alphas(math.radians(15.0))
    trajectory = simulate_square(alphas, TEXTBOOK)
    _, xd, xdd = square_path(trajectory.t)
    _, ad, add = orientation_profile(alphas, trajectory.t)
    q, qd, qdd = trajectory.q, trajectory.qd, trajectory.qdd
    jac = full_jacobian(q)
    assert np.max(np.abs((jac @ qd[..., None])[..., 0] - np.column_stack([xd, ad]))) < 1e-9
    acc = (jac @ qdd[..., None])[..., 0] + (full_jacobian_dot(q, qd) @ qd[..., None])[..., 0]
    assert np.max(np.abs(acc - np.column_stack([xdd, add]))) < 1e-9
    # Open-loop Euler integration of q̇ = J⁻¹ẋ drifts O(dt) from the prescribed path: ~1.7 mm after 2 s.
    x_ref, _, _ = square_path(trajectory.t)
    assert np.max(np.abs(forward_kinematics(q)[:, :2] - x_ref)) < 5e-3


@pytest.mark.parametrize("method,weight", [("local_weighted", "inverse_inertia"), ("local_unweighted", "identity")])
def test_local_solution_minimises_its_torque_norm(method, weight):
    """With k = 1 the resolved q̈ minimises τᵀM⁻¹τ (case 1) resp. τᵀτ (case 2) over the constraint's solutions."""
    rng = np.random.default_rng(1)
    q = np.array([0.6, 1.3, -1.9])
    qd = rng.normal(size=3)
    xdd = rng.normal(size=2)
    qdd = local_acceleration(method, q, qd, xdd, 1.0, TEXTBOOK)
    null = np.linalg.svd(task_jacobian(q))[2][-1]  # J null = 0
    metric = np.linalg.inv(mass_matrix(q)) if weight == "inverse_inertia" else np.eye(3)

    def cost(acc):
        tau = inverse_dynamics(q, qd, acc)
        return tau @ metric @ tau

    base = cost(qdd)
    for step in (-1e-2, -1e-4, 1e-4, 1e-2):
        assert cost(qdd + step * null) > base


def test_trajectory_arrays_are_read_only_and_interpolate():
    trajectory = simulate_local("local_weighted", 0.0, 0.0, TEXTBOOK, duration=0.1)
    assert isinstance(trajectory, PlannedTrajectory) and trajectory.q.shape == (101, 3)
    with pytest.raises(ValueError):
        trajectory.q[0, 0] = 1.0
    q, qd, qdd, tau = trajectory.interpolate(trajectory.t[7])
    assert np.allclose(q, trajectory.q[7]) and np.allclose(tau, trajectory.tau[7])
    energy, peaks = torque_metrics(trajectory.tau)
    assert energy == pytest.approx(np.mean(np.linalg.norm(trajectory.tau, axis=1)))
    assert np.allclose(peaks, np.abs(trajectory.tau).max(axis=0))


def test_batched_objective_equals_single_runs():
    k = np.array([0.0, 0.5])
    alpha = np.radians([0.0, 20.0])
    batch = local_objective("local_unweighted", k, alpha, TEXTBOOK, duration=0.3)
    singles = [simulate_local("local_unweighted", ki, ai, TEXTBOOK, duration=0.3).E for ki, ai in zip(k, alpha)]
    assert np.allclose(batch, singles, rtol=1e-12)


# ----------------------------------------------------------------------------------------- Table 4 ------------


def test_table4_has_every_case():
    expected = {f"{c}{l}" for c in "12" for l in "abcdefgh"} | {"3", "4", "5a", "5b", "5c"}
    assert set(TABLE4_CASES) == expected
    assert TABLE4_CASES["1a"] == ("local_weighted", 0.0, 0.0, ())
    assert TABLE4_CASES["1h"].optimise == ("k", "alpha_1a")
    assert TABLE4_CASES["5c"].alpha_1a_deg == 30.0


@pytest.mark.parametrize("name", ["1a", "2a", "5a"])
def test_published_model_reproduces_table_4(published_runs, name):
    """With the appendix's M11, E and each max|τ_i| are within 0.5 % of the published row."""
    result = published_runs[name]
    measured = np.concatenate([[result.E], result.tau_max])
    assert np.allclose(measured, TABLE4_PUBLISHED[name], rtol=5e-3, atol=0.0), measured


def test_textbook_model_gives_50_88_for_1a(textbook_1a):
    assert textbook_1a.E == pytest.approx(50.88, abs=0.01)
    assert abs(textbook_1a.E / TABLE4_PUBLISHED["1a"][0] - 1) > 2e-3  # and so does not reproduce 51.03


def test_case_5a_is_the_case_5_profile(published_runs):
    direct = simulate_square(case5_vertex_alphas(0.0), PUBLISHED)
    assert np.allclose(direct.tau, published_runs["5a"].trajectory.tau)


# ----------------------------------------------------------------------------------------- feasibility --------


def test_infeasible_initial_orientation_gets_a_graded_penalty():
    alphas = np.radians([0.0, -25.0, -30.0, -60.0, 170.0, 150.0])
    cost = local_objective("local_weighted", np.zeros(alphas.size), alphas, PUBLISHED, duration=0.05)
    assert cost[0] < 100.0
    assert np.all(cost[1:] > INFEASIBLE_COST)
    assert cost[1] < cost[2] < cost[3]  # further below −24.295° costs more
    assert cost[5] < cost[4]  # 150° is nearer the upper bound 114.295° than 170°
    assert cost[2] == pytest.approx(INFEASIBLE_COST * (1 + math.radians(30.0 - 24.29519)), rel=1e-4)


def test_infeasible_orientation_path_gets_a_graded_penalty():
    good = case5_vertex_alphas(0.0)
    bad, worse = good.copy(), good.copy()
    bad[2], worse[2] = math.radians(0.0), math.radians(-20.0)  # vertex 3 needs α in about [17°, 73°]
    cost = square_objective("global_unweighted", np.array([good, bad, worse]), PUBLISHED, duration=2.0)
    assert cost[0] < 100.0 and INFEASIBLE_COST < cost[1] < cost[2]


def test_user_given_unreachable_alpha_raises_with_the_range():
    with pytest.raises(ValueError, match=r"-24\.295, 114\.295"):
        run_case("1a", PUBLISHED, alpha_1a_deg=-30.0)
    with pytest.raises(ValueError, match=r"-24\.295, 114\.295"):
        simulate_local("local_unweighted", 0.0, math.radians(120.0))
    with pytest.raises(ValueError, match="unknown case"):
        run_case("6a")
    with pytest.raises(ValueError, match="optimises the orientation"):
        run_case("1h", alpha_1a_deg=10.0)
    with pytest.raises(ValueError, match="no fixed k"):
        run_case("1b", k=0.5)


# ----------------------------------------------------------------------------------------- optimiser ----------


def test_tiny_optimisation_smoke_with_cache(tmp_path):
    settings = OptimiserSettings(maxiter=2, popsize=4, polish_maxiter=2)
    updates = []
    result = run_case("1g", PUBLISHED, settings=settings, cache_dir=tmp_path, progress=updates.append,
                      duration=0.5)
    assert not result.from_cache and result.objective < INFEASIBLE_COST
    assert result.objective == pytest.approx(result.E, rel=1e-9)
    assert -math.pi <= result.alpha_1a <= math.pi and result.k == 0.0
    assert [u.stage for u in updates][:2] == ["start", "de"] and updates[-1].stage == "done"
    assert all(u.generations == 2 for u in updates)
    assert updates[-1].best_cost == pytest.approx(result.objective)
    assert min(u.best_cost for u in updates if u.stage == "de") >= result.objective - 1e-12
    table = json.loads((tmp_path / CACHE_FILE).read_text())
    assert len(table) == 1
    cached_updates = []
    again = run_case("1g", PUBLISHED, settings=settings, cache_dir=tmp_path, duration=0.5,
                     progress=cached_updates.append)
    assert [u.stage for u in cached_updates] == ["cached"]
    assert again.from_cache and again.alpha_1a == result.alpha_1a and again.E == result.E
    other = run_case("1g", PUBLISHED, settings=OptimiserSettings(maxiter=1, popsize=4, polish=False),
                     cache_dir=tmp_path, duration=0.5)
    assert not other.from_cache and len(json.loads((tmp_path / CACHE_FILE).read_text())) == 2


# ----------------------------------------------------------------------------------------- computed torque ----


def test_computed_torque_gives_the_commanded_acceleration_with_an_exact_model():
    law = ComputedTorquePD(kp=[100.0, 80.0, 60.0], kd=20.0)
    q, qd = np.array([0.5, 1.2, -1.5]), np.array([0.3, -0.2, 0.1])
    refs = (np.array([0.55, 1.1, -1.4]), np.array([0.0, 0.1, 0.2]), np.array([1.0, -2.0, 0.5]))
    tau = law.torque(q, qd, *refs)
    expected = refs[2] + law.kd * (refs[1] - qd) + law.kp * (refs[0] - q)
    assert np.allclose(forward_dynamics(q, qd, tau), expected)
    assert np.allclose(tau, mass_matrix(q) @ expected + coriolis(q, qd) + gravity(q))


def test_computed_torque_tracks_the_planned_trajectory():
    """Closed loop on the RK4 plant (τ held 1 ms): an initial 0.05 rad offset decays as ë + 2ζω ė + ω² e = 0.

    The source's Euler samples are consistent only to O(dt) (q_ref leads ∫q̇_ref by about dt/2 · q̇), which
    leaves a tracking floor below 1e-3 rad; the offset run must converge onto the run started on the reference.
    """
    trajectory = simulate_local("local_weighted", 0.0, 0.0, TEXTBOOK, duration=0.6)
    law = ComputedTorquePD.from_natural_frequency(30.0, 1.0)
    assert np.allclose(law.kp, 900.0) and np.allclose(law.kd, 60.0)
    plant = RrrPlant(max_substep=1e-3)

    def closed_loop(offset):
        x = plant.initial_state(trajectory.q[0] + offset)
        states = [x]
        for n in range(len(trajectory.t) - 1):
            tau = law.torque(x[:3], x[3:], trajectory.q[n], trajectory.qd[n], trajectory.qdd[n])
            x = plant.step(x, tau, 1e-3)
            states.append(x)
        return np.array(states)

    on_reference, offset = closed_loop(0.0), closed_loop(0.05)
    assert np.max(np.abs(on_reference[:, :3] - trajectory.q)) < 1e-3
    gap = np.max(np.abs(offset[:, :3] - on_reference[:, :3]), axis=1)
    # Critically damped at 30 rad/s: (1 + ωt) e^(−ωt) is 0.20 at 0.1 s and 2.4e-4 at 0.4 s (×0.05 rad).
    assert gap[100] == pytest.approx(0.05 * 4 * math.exp(-3), rel=0.1)
    assert gap[400] < 0.05 * 13 * math.exp(-12) * 1.5


def test_computed_torque_rejects_bad_gains():
    with pytest.raises(ValueError):
        ComputedTorquePD(kp=-1.0, kd=1.0)
    with pytest.raises(ValueError):
        ComputedTorquePD(kp=[1.0, np.nan, 1.0], kd=1.0)
    with pytest.raises(ValueError):
        ComputedTorquePD.from_natural_frequency(0.0)
