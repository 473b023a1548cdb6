"""The model of a described arm: layout, every term of the equations, rest states, the linearisation against
finite differences, and the energy balance. On a spatial arm with a rigid, two elastic and a passive joint."""
import dataclasses
import math

import numpy as np
import pytest

from arm_urdf.description import load, parse
from arm_urdf.errors import UrdfError
from arm_urdf.model import UrdfArm
from urdf_samples import MIXED, URDF_DIR, joint, links, robot, transmission

ARM = UrdfArm(parse(MIXED, path="mixed.urdf"))
RNG = np.random.default_rng(28)


def random_state(arm=ARM, scale=1.0):
    x = RNG.uniform(-1.0, 1.0, arm.state_size) * scale
    x[0:2 * arm.link_count:2] = RNG.uniform(-0.8, 0.8, arm.link_count)
    return x


def test_the_published_joints_motors_and_state_layout():
    assert ARM.joint_names == ("j1", "j2", "j3", "j4", "m2", "m4")
    assert ARM.motor_names == ("m1", "m2", "m4")
    assert (ARM.link_count, ARM.rotor_count, ARM.state_size) == (4, 2, 12)
    assert ARM.motor_joint == (0, 1, 3) and ARM.motor_rotor == (None, 4, 5)


def test_the_actuators_on_the_link_side():
    np.testing.assert_allclose(ARM.torque_per_current, [50 * 0.05, 80 * 0.04, 10 * 0.02], rtol=1e-15)
    np.testing.assert_allclose(ARM.rotor_inertia, [2500 * 2e-5, 6400 * 1e-5, 100 * 3e-5], rtol=1e-15)
    np.testing.assert_allclose(ARM.rotor_damping, [2500 * 1e-5, 6400 * 2e-6, 100 * 1e-5], rtol=1e-15)
    np.testing.assert_array_equal(ARM.stiffness, [0.0, 300.0, 50.0])
    np.testing.assert_array_equal(ARM.spring_damping, [0.0, 2.0, 0.1])
    np.testing.assert_array_equal(ARM.current_limits, [20.0, 15.0, 5.0])
    # the rigid motor's reflected friction joins its joint's damping, the elastic ones' stay on their rotors
    np.testing.assert_allclose(ARM.link_damping, [0.2 + 0.025, 0.1, 0.5, 0.05], rtol=1e-15)


def test_the_joint_limits_with_nan_where_the_file_has_none():
    np.testing.assert_array_equal(ARM.limits.lower, [-2.5, -1.5, -0.1, np.nan])
    np.testing.assert_array_equal(ARM.limits.upper, [2.5, 1.5, 0.2, np.nan])
    np.testing.assert_array_equal(ARM.limits.velocity, [3.0, 2.0, 0.5, 4.0])
    np.testing.assert_array_equal(ARM.limits.effort, [40.0, 30.0, 100.0, 5.0])


def test_every_term_of_the_equations():
    """M q̈ + C q̇ + g = τ on the links, and the rotors' rows, written out by hand."""
    x, i = random_state(scale=2.0), np.array([1.5, -2.0, 0.7])
    xdot = ARM.derivative(x, i)
    q, v, th, w = x[0:8:2], x[1:8:2], x[8::2], x[9::2]
    spring = np.array([300.0 * (th[0] - q[1]) + 2.0 * (w[0] - v[1]), 50.0 * (th[1] - q[3]) + 0.1 * (w[1] - v[3])])
    tau = np.array([2.5 * 1.5 - (0.2 + 0.025) * v[0], spring[0] - 0.1 * v[1], -0.5 * v[2], spring[1] - 0.05 * v[3]])
    np.testing.assert_array_equal(xdot[0::2], x[1::2])
    np.testing.assert_allclose(ARM.mass(q) @ xdot[1:8:2] + ARM.nonlinear(q, v), tau, rtol=1e-12, atol=1e-12)
    rotor = [(3.2 * -2.0 - 0.0128 * w[0] - spring[0]) / 0.064, (0.2 * 0.7 - 0.001 * w[1] - spring[1]) / 0.003]
    np.testing.assert_allclose(xdot[9::2], rotor, rtol=1e-12)
    np.testing.assert_allclose(ARM.spring_torque(x), spring, rtol=1e-12)
    np.testing.assert_array_equal(ARM.rates(x, ARM.drive(i)), xdot)
    drive = ARM.drive(i)
    np.testing.assert_allclose(drive[:12], [0] * 9 + [3.2 * -2.0 / 0.064, 0, 0.2 * 0.7 / 0.003], rtol=1e-14)
    np.testing.assert_allclose(drive[12:], [2.5 * 1.5, 0.0, 0.0, 0.0], rtol=1e-15)


def test_the_mass_matrix_holds_the_rigid_rotor_only():
    q = random_state()[0:8:2]
    without = UrdfArm(parse(MIXED), overrides={"m1.rotor_inertia": 0.0})
    np.testing.assert_allclose(ARM.mass(q) - without.mass(q), np.diag([0.05, 0.0, 0.0, 0.0]), atol=1e-15)
    M = ARM.mass(q)
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0.0


def test_gravity_is_the_gradient_of_the_potential_and_the_bias_at_rest():
    q = random_state()[0:8:2]
    h = 1e-6
    potential = [(ARM.energy(ARM.state(q + h * e)) - ARM.energy(ARM.state(q - h * e))) / (2 * h) for e in np.eye(4)]
    np.testing.assert_allclose(ARM.gravity(q), potential, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(ARM.nonlinear(q, np.zeros(4)), ARM.gravity(q), rtol=1e-14, atol=1e-14)
    assert np.abs(ARM.gravity(q)).max() > 1.0


def test_the_gravity_vector_is_the_models():
    q = random_state()[0:8:2]
    np.testing.assert_allclose(UrdfArm(parse(MIXED), gravity=(0.0, 0.0, -19.62)).gravity(q), 2.0 * ARM.gravity(q),
                               rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(UrdfArm(parse(MIXED), gravity=(0.0, 0.0, 0.0)).gravity(q), np.zeros(4))
    sideways = UrdfArm(parse(MIXED), gravity=(9.81, 0.0, 0.0)).gravity(np.zeros(4))
    assert abs(sideways[0]) > 0.1 and abs(ARM.gravity(np.zeros(4))[0]) < 1e-12   # j1 turns about the vertical


def test_the_linearisation_matches_central_differences_anywhere():
    for _ in range(5):
        x, i = random_state(scale=1.5), RNG.uniform(-3, 3, 3)
        A, B = ARM.linearise(x, i)
        h = 1e-6
        A_fd = np.column_stack([(ARM.derivative(x + h * e, i) - ARM.derivative(x - h * e, i)) / (2 * h)
                                for e in np.eye(12)])
        B_fd = np.column_stack([(ARM.derivative(x, i + h * e) - ARM.derivative(x, i - h * e)) / (2 * h)
                                for e in np.eye(3)])
        scale = np.abs(A_fd).max()
        np.testing.assert_allclose(A, A_fd, rtol=1e-6, atol=1e-7 * scale)
        np.testing.assert_allclose(B, B_fd, rtol=1e-6, atol=1e-9)
    assert A.shape == (12, 12) and B.shape == (12, 3)


def test_the_state_matrix_matches_central_differences_and_outlives_the_next_call():
    """A alone (the exponential stepper's Jacobian), and a fresh array: a later linearisation elsewhere, which
    reuses Pinocchio's buffers, leaves it as it was."""
    rng = np.random.default_rng(5)   # its own draws: the module's sequence stays the other tests'
    x, elsewhere, i = rng.uniform(-0.8, 0.8, 12), rng.uniform(-0.8, 0.8, 12), rng.uniform(-3, 3, 3)
    h = 1e-6
    A_fd = np.column_stack([(ARM.derivative(x + h * e, i) - ARM.derivative(x - h * e, i)) / (2 * h)
                            for e in np.eye(12)])
    A = ARM.state_matrix(x, i)
    kept = A.copy()
    ARM.linearise(elsewhere, -i)
    ARM.state_matrix(elsewhere, i)
    np.testing.assert_array_equal(A, kept)
    np.testing.assert_allclose(A, A_fd, rtol=1e-6, atol=1e-7 * np.abs(A_fd).max())


def test_the_power_balance():
    """dE/dt along the motion = the motors' power − every friction's and damper's loss."""
    for _ in range(5):
        x, i = random_state(scale=2.0), RNG.uniform(-3, 3, 3)
        f = ARM.derivative(x, i)
        h = 1e-6
        rate = (ARM.energy(x + h * f) - ARM.energy(x - h * f)) / (2 * h)
        v, w = x[1:8:2], x[9::2]
        power = 2.5 * i[0] * v[0] + 3.2 * i[1] * w[0] + 0.2 * i[2] * w[1]
        loss = (np.sum(ARM.link_damping * v ** 2) + 0.0128 * w[0] ** 2 + 0.001 * w[1] ** 2
                + 2.0 * (w[0] - v[1]) ** 2 + 0.1 * (w[1] - v[3]) ** 2)
        assert rate == pytest.approx(power - loss, rel=1e-6, abs=1e-8)


def test_energy_is_conserved_without_friction_and_current():
    frictionless = {f"{j}.damping": 0.0 for j in ("j1", "j2", "j3", "j4")}
    frictionless.update({"m1.viscous_friction": 0.0, "m2.viscous_friction": 0.0, "m4.viscous_friction": 0.0,
                         "m2.damping": 0.0, "m4.damping": 0.0})
    arm = UrdfArm(parse(MIXED), overrides=frictionless)
    x, i, h = random_state(arm), np.zeros(3), 1e-4
    start = arm.energy(x)
    for _ in range(2000):
        k1 = arm.derivative(x, i)
        k2 = arm.derivative(x + h / 2 * k1, i)
        k3 = arm.derivative(x + h / 2 * k2, i)
        k4 = arm.derivative(x + h * k3, i)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert abs(arm.energy(x) - start) < 1e-7 * max(1.0, abs(start))
    assert np.abs(x[1::2]).max() > 0.1        # it moved


def test_the_energy_terms():
    x = np.zeros(12)
    x[9] = 2.0                                 # rotor m2 spinning alone
    x[10] = 0.1                                # rotor m4 twisted against its link
    at_rest = ARM.energy(np.zeros(12))
    assert ARM.energy(x) - at_rest == pytest.approx(0.5 * 0.064 * 4.0 + 0.5 * 50.0 * 0.01, rel=1e-12)


def test_the_rest_state_holds_gravity_through_the_springs():
    q = np.array([0.3, 0.0, 0.05, 1.0])
    x, i = ARM.equilibrium(q)
    g = ARM.gravity(q)
    assert abs(g[1]) > 1.0 and abs(g[3]) > 0.01
    np.testing.assert_array_equal(x[0:8:2], q)
    np.testing.assert_array_equal(x[1::2], np.zeros(6))
    np.testing.assert_allclose(x[8::2], [q[1] + g[1] / 300.0, q[3] + g[3] / 50.0], rtol=1e-15)
    np.testing.assert_allclose(i, [g[0] / 2.5, g[1] / 3.2, g[3] / 0.2], rtol=1e-15)
    np.testing.assert_allclose(ARM.derivative(x, i), np.zeros(12), atol=1e-12)


def test_a_passive_joint_that_gravity_moves_cannot_be_held():
    with pytest.raises(UrdfError) as caught:
        ARM.equilibrium([0.0, 0.4, 0.0, 0.0])
    message = str(caught.value)
    assert message.startswith("mixed.urdf: joint 'j3': passive, and gravity pulls it with ")
    assert message.endswith("at this pose (allowed: a pose where gravity exerts no torque on the passive joints, or "
                            "a motor on them)")
    pulled = float(message.split("pulls it with ")[1].split()[0])
    assert pulled == pytest.approx(ARM.gravity([0.0, 0.4, 0.0, 0.0])[2], rel=1e-5)
    held = UrdfArm(parse(MIXED), default_reduction=30.0)
    x, i = held.equilibrium([0.0, 0.4, 0.0, 0.0])
    np.testing.assert_allclose(held.derivative(x, i), np.zeros(12), atol=1e-12)


@pytest.mark.parametrize("gravity", [1e-8, 9.81])
def test_the_tolerance_on_a_passive_joint_is_relative_to_the_largest_gravity_torque(gravity):
    """|g_j3| ≤ 1e-9 (1 + max |g|) counts as no pull: half of it passes, one and a half does not, with gravity
    so weak that max |g| ≪ 1 and with the real one (max |g| ≈ 5 N·m)."""
    arm = UrdfArm(parse(MIXED), gravity=(0.0, 0.0, -gravity))
    per_radian = arm.gravity([0.0, 1e-3, 0.0, 0.0])[2] / 1e-3       # g_j3 ∝ sin q2, near q2 = 0
    for share, held in ((0.5, True), (1.5, False)):
        q2 = share * 1e-9 * (1.0 + np.abs(arm.gravity([0.0, 0.0, 0.0, 0.0])).max()) / abs(per_radian)
        pose = [0.0, q2, 0.0, 0.0]
        if held:
            arm.equilibrium(pose)
        else:
            with pytest.raises(UrdfError, match="joint 'j3': passive"):
                arm.equilibrium(pose)


def test_state_puts_the_rotors_on_their_links():
    x = ARM.state([0.1, 0.2, 0.3, 0.4], [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(x, [0.1, 1.0, 0.2, 2.0, 0.3, 3.0, 0.4, 4.0, 0.2, 2.0, 0.4, 4.0])
    np.testing.assert_array_equal(ARM.state([0.1, 0.2, 0.3, 0.4])[1::2], np.zeros(6))


def test_a_continuous_joint_is_one_angle_and_periodic():
    x, i = random_state(), RNG.uniform(-1, 1, 3)
    turned = x.copy()
    turned[6] += 2 * math.pi
    turned[10] += 2 * math.pi                  # its rotor turns with it, the spring unchanged
    np.testing.assert_allclose(ARM.derivative(turned, i)[1::2], ARM.derivative(x, i)[1::2], rtol=1e-9, atol=1e-10)


def test_default_reduction_and_overrides_reach_the_model():
    arm = UrdfArm(parse(MIXED), default_reduction=30.0, overrides={"m2.stiffness": 480.0})
    assert arm.motor_names == ("m1", "m2", "j3_motor", "m4") and arm.motor_joint == (0, 1, 2, 3)
    assert arm.motor_rotor == (None, 4, None, 5)
    np.testing.assert_allclose(arm.torque_per_current, [2.5, 3.2, 30.0, 0.2], rtol=1e-15)
    np.testing.assert_array_equal(arm.stiffness, [0.0, 480.0, 0.0, 50.0])
    assert arm.description.actuator_of("j3").reduction == 30.0


def test_the_model_is_immutable():
    with pytest.raises(AttributeError) as caught:
        ARM.joint_names = ("x",)
    assert str(caught.value) == "UrdfArm is immutable: build another one instead of setting 'joint_names'"
    with pytest.raises(dataclasses.FrozenInstanceError):
        ARM.limits.lower = None
    with pytest.raises(AttributeError):
        ARM.rotor_count = 0
    for array in (ARM.torque_per_current, ARM.rotor_inertia, ARM.stiffness, ARM.link_damping, ARM.limits.lower):
        with pytest.raises(ValueError):
            array[0] = 1.0


def test_mimic_joints_are_refused_unless_locked():
    text = robot(links("a", "b", "c") + joint("j", "a", "b") + joint("k", "b", "c", extra='<mimic joint="j"/>'))
    with pytest.raises(UrdfError, match=r"^<string>: joint 'k' <mimic>: mimic joints are not modelled \(allowed: a "
                                        r"joint without <mimic>, or locked \(Description.locked\)\)$"):
        UrdfArm(parse(text))
    assert UrdfArm(parse(text).locked(["k"])).joint_names == ("j",)


def test_limits_of_a_set_point():
    ARM.within_limits([2.5, -1.5, 0.2, 100.0])
    with pytest.raises(UrdfError) as caught:
        ARM.within_limits([0.0, 0.0, 0.25, 0.0])
    assert str(caught.value) == ("mixed.urdf: set point of joint 'j3': 0.25 is outside the limits (allowed: "
                                 "[-0.1, 0.2])")
    with pytest.raises(UrdfError, match=r"start of joint 'j1': -2.6 is outside"):
        ARM.within_limits([-2.6, 0.0, 0.0, 0.0], what="start")
    with pytest.raises(UrdfError, match=r"joint 'j4' <limit lower>: missing"):
        ARM.require_limits()
    ARM.require_limits(("velocity", "effort"))


def test_a_rigid_arm_has_no_rotors():
    arm = UrdfArm(load(URDF_DIR / "rrr.urdf"))
    assert arm.rotor_count == 0 and arm.state_size == 6 and arm.joint_names == ("joint1", "joint2", "joint3")
    x = random_state(arm)
    A, B = arm.linearise(x, np.ones(3))
    assert A.shape == (6, 6) and B.shape == (6, 3)
    assert arm.spring_torque(x).shape == (0,)
    assert np.isfinite(arm.energy(x))


def test_a_payload_adds_its_weight_to_the_joints_before_it():
    loaded = UrdfArm(parse(MIXED).with_payload("l2", 2.0, (0.2, 0.0, 0.0)))
    for q in ([0.3, 0.4, 0.05, 1.0], [-1.0, -0.7, 0.1, -2.0]):
        extra = loaded.gravity(q) - ARM.gravity(q)
        np.testing.assert_allclose(extra, [0.0, -2.0 * 9.81 * 0.2 * math.cos(q[1]), 0.0, 0.0], atol=1e-12)


def test_a_joint_that_moves_no_mass_is_refused():
    text = robot(links("a", "b") + '<link name="c"/>' + joint("j", "a", "b") + joint("k", "b", "c"))
    with pytest.raises(UrdfError) as caught:
        UrdfArm(parse(text, path="r.urdf"))
    assert str(caught.value) == ("r.urdf: joint 'k': moves no mass (allowed: an <inertial> with mass on a link "
                                 "after the joint, or a motor's rotor_inertia)")
    rotor = '<arm:motor torque_constant="1" rotor_inertia="1e-4"/>'
    assert UrdfArm(parse(text[:text.rindex("</robot>")] + transmission("k", "m", rotor) + "</robot>")).link_count == 2
    spinning = robot(links("a") + '<link name="c"><inertial><mass value="0"/><inertia iyy="0.1"/></inertial></link>'
                     + joint("k", "a", "c"))
    assert np.isfinite(UrdfArm(parse(spinning)).derivative(np.zeros(2), [])).all()   # a flywheel: no mass, inertia
    weighed = robot(links("a") + '<link name="c"><inertial><mass value="1"/></inertial></link>' + joint("k", "a", "c"))
    assert UrdfArm(parse(weighed)).link_count == 1
    ideal = text[:text.rindex("</robot>")] + transmission("k", "m") + "</robot>"
    with pytest.raises(UrdfError, match="joint 'k': moves no mass"):
        UrdfArm(parse(ideal))


def test_what_pinocchio_refuses_is_one_line(monkeypatch):
    import pinocchio

    def refuse(xml):
        raise ValueError("The XML stream does not contain\na valid URDF model.")
    monkeypatch.setattr(pinocchio, "buildModelFromXML", refuse)
    with pytest.raises(UrdfError) as caught:
        UrdfArm(parse(MIXED, path="mixed.urdf"))
    assert str(caught.value) == ("mixed.urdf: <robot>: Pinocchio refused the rigid body (The XML stream does not "
                                 "contain a valid URDF model.) (allowed: a tree of links and joints)")
