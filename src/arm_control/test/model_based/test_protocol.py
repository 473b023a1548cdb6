"""arm_control.model_based.protocol: the model a law is written against, and the helpers every law shares, on a
hand-written model (a duck type) and on flex1 from its URDF against Spong's equations."""
import math
import typing
from types import SimpleNamespace

import numpy as np
import pytest

from arm_control.model_based import protocol
from arm_control.model_based.protocol import (ArmModel, gravity_current, link_positions, link_velocities,
                                              motor_positions, reference_state)


def toy():
    """Two links and two motors: motor a drives link 1 rigidly, motor b drives link 0 through a spring whose rotor
    is published third. Gravity g(q) = (3 sin q0, 2 cos q1); springs of k = 50; N k_t = (4, 0.5)."""
    k = 50.0

    def gravity(q):
        return np.array([3.0 * math.sin(q[0]), 2.0 * math.cos(q[1])])

    def equilibrium(q):
        q = np.asarray(q, dtype=float)
        g = gravity(q)
        x = np.array([q[0], 0.0, q[1], 0.0, q[0] + g[0] / k, 0.0])
        return x, g[[1, 0]] / np.array([4.0, 0.5])
    return SimpleNamespace(link_count=2, rotor_count=1, motor_joint=(1, 0), motor_rotor=(None, 2),
                           torque_per_current=np.array([4.0, 0.5]), gravity=gravity, equilibrium=equilibrium)


def test_a_motor_moves_its_rotor_or_else_its_link():
    assert motor_positions(toy()).tolist() == [1, 2]
    assert motor_positions(toy()).dtype.kind == "i"
    rigid = SimpleNamespace(motor_joint=(0, 1, 2), motor_rotor=(None, None, None))
    assert motor_positions(rigid).tolist() == [0, 1, 2]
    elastic = SimpleNamespace(motor_joint=(2, 0), motor_rotor=(3, 4))
    assert motor_positions(elastic).tolist() == [3, 4]


def test_the_links_positions_and_velocities_are_the_interleaved_states_first_n_pairs():
    x = [10.0, 11.0, 20.0, 21.0, 30.0, 31.0]     # q0 v0 q1 v1 θ ω
    np.testing.assert_array_equal(link_positions(x, toy()), [10.0, 20.0])
    np.testing.assert_array_equal(link_velocities(x, toy()), [11.0, 21.0])
    one = SimpleNamespace(link_count=1)
    np.testing.assert_array_equal(link_positions(np.arange(6), one), [0.0])
    np.testing.assert_array_equal(link_velocities(np.arange(6), one), [1.0])
    assert link_positions([1, 2], one).dtype == float


def test_the_gravity_current_is_each_motors_share_of_its_links_gravity():
    q = [0.5, 0.3]
    np.testing.assert_allclose(gravity_current(toy(), q), [2.0 * math.cos(0.3) / 4.0, 3.0 * math.sin(0.5) / 0.5],
                               rtol=1e-15)


def test_the_reference_at_rest_is_the_models_equilibrium():
    x = reference_state(toy(), [0.5, 0.3])
    np.testing.assert_allclose(x, [0.5, 0.0, 0.3, 0.0, 0.5 + 3.0 * math.sin(0.5) / 50.0, 0.0], rtol=1e-15)
    np.testing.assert_array_equal(reference_state(toy(), [0.5, 0.3], None), x)


def test_a_moving_reference_moves_each_rotor_with_its_link():
    x = reference_state(toy(), [0.5, 0.3], [1.5, -2.0])
    np.testing.assert_allclose(x, [0.5, 1.5, 0.3, -2.0, 0.5 + 3.0 * math.sin(0.5) / 50.0, 1.5], rtol=1e-15)
    x = reference_state(toy(), [0.5, 0.3], (0, 4))      # integers are velocities too
    assert x[1::2].tolist() == [0.0, 4.0, 0.0]


def test_flex1_from_its_urdf_against_spongs_equations():
    """A 1 kg link with its centre of mass 0.3 m below the joint: g(q) = m g l sin q; the rotor holds it through
    the spring of k = 100 N·m/rad at θ = q + g/k; N k_t = 100 · 0.026 = 2.6 N·m/A carries g(q)."""
    from arm_urdf.description import load
    from arm_urdf.model import UrdfArm
    from urdf_samples import URDF_DIR
    arm = UrdfArm(load(URDF_DIR / "flex1.urdf"))
    g = 1.0 * 9.81 * 0.3 * math.sin(0.7)
    assert motor_positions(arm).tolist() == [1]
    assert gravity_current(arm, [0.7])[0] == pytest.approx(g / 2.6, rel=1e-12)
    x = reference_state(arm, [0.7], [0.25])
    np.testing.assert_allclose(x, [0.7, 0.25, 0.7 + g / 100.0, 0.25], rtol=1e-12)
    np.testing.assert_allclose(link_positions(x, arm), [0.7])
    np.testing.assert_allclose(link_velocities(x, arm), [0.25])


def test_the_urdf_arm_has_every_member_of_the_protocol():
    from arm_urdf.description import load
    from arm_urdf.model import UrdfArm
    from urdf_samples import URDF_DIR
    arm = UrdfArm(load(URDF_DIR / "rrr.urdf"))
    members = set(typing.get_type_hints(ArmModel)) | {"gravity", "mass", "nonlinear", "equilibrium", "linearise",
                                                      "require_limits"}
    assert {"joint_names", "motor_rotor", "current_limits", "limits"} <= members
    missing = [name for name in sorted(members) if not hasattr(arm, name)]
    assert missing == []
    assert protocol.ArmModel._is_protocol
