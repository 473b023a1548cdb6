"""Our own arms through the URDF path against their hand-written models: flex1, flex2 (its physically consistent
variant) and rrr (the textbook inertia).

Measured over 2000 random states each (positions ±3 rad, velocities ±3 rad/s, currents ±5 A or torques ±50 N·m),
as max |ours − theirs| / max |theirs|: flex1's ẋ 4.4e-14, flex2's 7.4e-15 (entry by entry up to 9e-13, on entries
near zero), rrr's q̈ 5.1e-15; flex1's rest state and linearisation 2e-16; flex2's rest currents 1.6e-13
relative; flex2's linearisation against its own central-difference Jacobian 9e-10 (that Jacobian's truncation).
The tests hold the models to TOLERANCE = 1e-12: rounding differs (Pinocchio's spatial algebra against closed
forms, and the spring written as k θ − k q), the equations do not.
"""
import math

import numpy as np
import pytest

from arm_urdf.description import load
from arm_urdf.model import UrdfArm
from urdf_samples import URDF_DIR

from arm_flex1 import model as flex1
from arm_flex2 import model as flex2
from arm_rrr import model as rrr

TOLERANCE = 1e-12
RNG = np.random.default_rng(2022)
FLEX1 = UrdfArm(load(URDF_DIR / "flex1.urdf"))
FLEX2 = UrdfArm(load(URDF_DIR / "flex2.urdf"), gravity=(0.0, 0.0, -9.8))
FLEX2_PHYSICAL = flex2.Flex2Params(variant="physical")
RRR = UrdfArm(load(URDF_DIR / "rrr.urdf"))


def interleaved(q, v) -> np.ndarray:
    """rrr's state (q, q̇) in the stack's layout."""
    x = np.empty(2 * len(q))
    x[0::2], x[1::2] = q, v
    return x


def worst(ours, theirs) -> float:
    """max |ours − theirs| over max |theirs|."""
    return float(np.max(np.abs(np.asarray(ours) - np.asarray(theirs))) / np.max(np.abs(theirs)))


# --- flex1 -----------------------------------------------------------------------------------------------------

def test_flex1_publishes_the_same_joints_and_motor():
    assert FLEX1.joint_names == flex1.JOINT_NAMES and FLEX1.motor_names == flex1.MOTOR_NAMES


def test_flex1_dynamics_equal_the_hand_written_model():
    p = flex1.Flex1Params()
    errors = []
    for _ in range(500):
        x, i = RNG.uniform(-3, 3, 4), RNG.uniform(-5, 5)
        errors.append(worst(FLEX1.derivative(x, [i]), flex1.derivative(p, x, i)))
    assert max(errors) < TOLERANCE


def test_flex1_link_side_values_are_the_gear_times_the_motors():
    p = flex1.Flex1Params()
    assert FLEX1.torque_per_current[0] == pytest.approx(p.k_t, rel=1e-15)
    assert FLEX1.rotor_inertia[0] == pytest.approx(p.J, rel=1e-15)
    assert FLEX1.rotor_damping[0] == pytest.approx(p.b, rel=1e-15)
    assert FLEX1.stiffness[0] == p.k
    assert FLEX1.mass([0.0])[0, 0] == pytest.approx(p.I, rel=1e-15)


def test_flex1_rest_and_linearisation_equal_the_hand_written_ones():
    p = flex1.Flex1Params()
    for q in (0.0, 0.7, -1.3, 2.9):
        x, i = FLEX1.equilibrium([q])
        x_ref, i_ref = flex1.equilibrium(p, q)
        np.testing.assert_allclose(x, x_ref, rtol=TOLERANCE, atol=TOLERANCE)
        assert i[0] == pytest.approx(i_ref, rel=TOLERANCE, abs=TOLERANCE)
        A, B = FLEX1.linearise(x, i)
        A_ref, B_ref = flex1.linearise(p, q)
        assert worst(A, A_ref) < TOLERANCE and worst(B, B_ref) < TOLERANCE


def test_flex1_energy_equals_the_hand_written_one_up_to_its_zero():
    p = flex1.Flex1Params()
    zero = FLEX1.energy(np.zeros(4)) - flex1.energy(p, np.zeros(4))
    for _ in range(50):
        x = RNG.uniform(-3, 3, 4)
        assert FLEX1.energy(x) - zero == pytest.approx(flex1.energy(p, x), rel=TOLERANCE, abs=TOLERANCE)


# --- flex2, physical -------------------------------------------------------------------------------------------

def test_flex2_publishes_the_same_joints_and_motors():
    assert FLEX2.joint_names == flex2.JOINT_NAMES and FLEX2.motor_names == flex2.MOTOR_NAMES


def test_flex2_dynamics_equal_the_physical_variant():
    errors = []
    for _ in range(500):
        x, U = RNG.uniform(-3, 3, 8), RNG.uniform(-5, 5, 2)
        errors.append(worst(FLEX2.derivative(x, U), flex2.derivative(FLEX2_PHYSICAL, x, U)))
    assert max(errors) < TOLERANCE


def test_flex2_mass_matrix_and_gravity_equal_eqs_2_43_and_2_45():
    for _ in range(20):
        th = RNG.uniform(-3, 3, 2)
        np.testing.assert_allclose(FLEX2.mass(th), flex2.mass_matrix(FLEX2_PHYSICAL, th[1]), rtol=TOLERANCE)
        np.testing.assert_allclose(FLEX2.gravity(th), flex2.gravity(FLEX2_PHYSICAL, *th), rtol=TOLERANCE,
                                   atol=TOLERANCE)


def test_flex2_rest_is_the_physical_variants():
    for q in ([math.pi / 3, math.pi / 2], [0.2, -1.0], [-2.0, 0.5]):
        x, i = FLEX2.equilibrium(q)
        # a rounding of 1e-14 N·m on a 2e-4 kg·m² rotor is 5e-11 rad/s²
        np.testing.assert_allclose(flex2.derivative(FLEX2_PHYSICAL, x, i), np.zeros(8), atol=1e-9)
        np.testing.assert_allclose(flex2.equilibrium_current(FLEX2_PHYSICAL, x), i, rtol=TOLERANCE)


def test_flex2_linearisation_equals_the_hand_written_jacobian():
    """flex2's Jacobian is a central difference (relative step 1e-7): it agrees to its own truncation, ~1e-9."""
    for q in ([math.pi / 3, math.pi / 2], [0.4, 0.0]):
        x, i = FLEX2.equilibrium(q)
        A, B = FLEX2.linearise(x, i)
        assert worst(A, flex2.jacobian(FLEX2_PHYSICAL, x)) < 1e-8
        np.testing.assert_allclose(B, flex2.input_matrix(FLEX2_PHYSICAL), rtol=TOLERANCE)


def test_the_published_variant_is_no_rigid_body():
    """What the dissertation printed (P's signs, the motor row's −k_s x1) stays with the hand-written system."""
    published = flex2.Flex2Params(variant="published")
    x, U = np.array([math.pi / 3, 0.1, math.pi / 2, -0.2, 1.0, 0.0, 1.5, 0.0]), np.array([1.0, 1.0])
    assert worst(FLEX2.derivative(x, U), flex2.derivative(published, x, U)) > 0.1


# --- rrr, textbook ---------------------------------------------------------------------------------------------

def test_rrr_dynamics_equal_the_textbook_model():
    plant = rrr.RrrPlant(rrr.RrrParams())
    errors = []
    for _ in range(500):
        q, v, tau = RNG.uniform(-3, 3, 3), RNG.uniform(-3, 3, 3), RNG.uniform(-50, 50, 3)
        ours = RRR.derivative(interleaved(q, v), tau)
        theirs = plant.derivative(np.concatenate([q, v]), tau)
        np.testing.assert_array_equal(ours[0::2], v)
        errors.append(worst(ours[1::2], theirs[3:]))
    assert max(errors) < TOLERANCE


def test_rrr_mass_gravity_and_energy_equal_the_textbook_ones():
    p = rrr.RrrParams()
    zero = RRR.energy(np.zeros(6))
    for _ in range(20):
        q, v = RNG.uniform(-3, 3, 3), RNG.uniform(-3, 3, 3)
        np.testing.assert_allclose(RRR.mass(q), rrr.mass_matrix(q, p), rtol=TOLERANCE, atol=TOLERANCE)
        np.testing.assert_allclose(RRR.gravity(q), rrr.gravity(q, p), rtol=TOLERANCE, atol=1e-12)
        np.testing.assert_allclose(RRR.nonlinear(q, v) - RRR.gravity(q), rrr.coriolis(q, v, p), rtol=1e-11,
                                   atol=1e-11)
        energy = rrr.kinetic_energy(q, v, p) + rrr.potential_energy(q, p)
        assert RRR.energy(interleaved(q, v)) - zero == pytest.approx(energy, rel=TOLERANCE, abs=1e-11)


def test_rrr_motors_are_one_newton_metre_per_ampere():
    np.testing.assert_array_equal(RRR.torque_per_current, [1.0, 1.0, 1.0])
    assert RRR.motor_names == ("motor1", "motor2", "motor3")
