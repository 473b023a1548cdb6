"""arm_rrr.computed_torque: τ = M(q)(q̈_ref + K_d ė + K_p e) + c + g gives the commanded acceleration on an exact
model, tracks a planned trajectory with the designed error dynamics, and refuses bad gains."""
import math

import numpy as np
import pytest

from arm_rrr.computed_torque import ComputedTorquePD, controller_from_config
from arm_rrr.model import RrrParams, RrrPlant, coriolis, forward_dynamics, gravity, mass_matrix
from arm_rrr.planning.planner import simulate_local

TEXTBOOK = RrrParams()


def test_computed_torque_gives_the_commanded_acceleration_with_an_exact_model():
    law = ComputedTorquePD(kp=[100.0, 80.0, 60.0], kd=20.0)
    q, qd = np.array([0.5, 1.2, -1.5]), np.array([0.3, -0.2, 0.1])
    refs = (np.array([0.55, 1.1, -1.4]), np.array([0.0, 0.1, 0.2]), np.array([1.0, -2.0, 0.5]))
    tau = law.torque(q, qd, *refs)
    expected = refs[2] + law.kd * (refs[1] - qd) + law.kp * (refs[0] - q)
    assert np.allclose(forward_dynamics(q, qd, tau), expected)
    assert np.allclose(tau, mass_matrix(q) @ expected + coriolis(q, qd) + gravity(q))


def test_computed_torque_rejects_bad_gains():
    with pytest.raises(ValueError):
        ComputedTorquePD(kp=-1.0, kd=1.0)
    with pytest.raises(ValueError):
        ComputedTorquePD(kp=[1.0, np.nan, 1.0], kd=1.0)
    with pytest.raises(ValueError):
        ComputedTorquePD.from_natural_frequency(0.0)


def test_the_outer_loop_acceleration_by_hand():
    law = ComputedTorquePD(kp=[100.0, 80.0, 60.0], kd=[20.0, 10.0, 5.0])
    v = law.commanded_acceleration([0.5, 1.2, -1.5], [0.3, -0.2, 0.1], [0.55, 1.1, -1.4], [0.0, 0.1, 0.2],
                                   [1.0, -2.0, 0.5])
    np.testing.assert_allclose(v, [1.0 + 20 * -0.3 + 100 * 0.05, -2.0 + 10 * 0.3 + 80 * -0.1, 0.5 + 5 * 0.1 + 60 * 0.1],
                               rtol=1e-12, atol=1e-13)


def test_the_law_uses_its_own_model_of_the_arm():
    model = RrrParams(masses=(6.0, 2.5, 1.2))
    law = ComputedTorquePD(kp=50.0, kd=10.0, params=model)
    q, qd = np.array([0.2, 0.9, -0.4]), np.array([0.1, 0.2, -0.3])
    v = law.commanded_acceleration(q, qd, q + 0.1, qd, np.zeros(3))
    np.testing.assert_allclose(law(q, qd, q + 0.1, qd, np.zeros(3)),
                               mass_matrix(q, model) @ v + coriolis(q, qd, model) + gravity(q, model), rtol=1e-12)
    assert law.params is model


def test_gains_broadcast_to_three_read_only_joints():
    law = ComputedTorquePD(kp=4.0, kd=[1.0, 2.0, 3.0])
    assert law.kp.tolist() == [4.0, 4.0, 4.0] and law.kd.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError):
        law.kp[0] = 1.0
    zero = ComputedTorquePD(kp=0.0, kd=0.0)        # a pure model-based feedforward
    assert zero.kp.tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"^kd must be finite and >= 0 \(a scalar or three values\), got -1\.0$"):
        ComputedTorquePD(kp=1.0, kd=-1.0)
    with pytest.raises(ValueError, match=r"^kp must be finite and >= 0"):
        ComputedTorquePD(kp=np.inf, kd=1.0)


def test_natural_frequency_and_damping_give_the_gains():
    law = ComputedTorquePD.from_natural_frequency([10.0, 20.0, 30.0], [0.5, 1.0, 2.0])
    assert law.kp.tolist() == [100.0, 400.0, 900.0] and law.kd.tolist() == [10.0, 40.0, 120.0]
    assert ComputedTorquePD.from_natural_frequency(3.0).kd.tolist() == [6.0, 6.0, 6.0]     # ζ = 1 by default
    assert ComputedTorquePD.from_natural_frequency(3.0, 0.0).kd.tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"^need omega_n > 0 and zeta >= 0, got 2\.0, -0\.1$"):
        ComputedTorquePD.from_natural_frequency(2.0, -0.1)


def test_the_law_of_a_controller_configuration():
    config = {"omega_n": 20.0, "zeta": 0.7, "lengths": [1.0, 0.9, 0.8], "masses": [5.0, 2.0, 1.0],
              "thickness": 0.1, "g": 9.81}
    law = controller_from_config(config)
    assert law.kp.tolist() == [400.0] * 3 and law.kd.tolist() == pytest.approx([28.0] * 3)
    assert law.params == RrrParams(lengths=(1.0, 0.9, 0.8)) and law.params.mass_matrix == "textbook"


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
