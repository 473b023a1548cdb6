"""The design rules of arm_control.model_based (Bryson's weights, the bandwidth rule) and its model protocol's
helpers, on a duck-typed model whose numbers are chosen by hand, and on flex1 from its URDF."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from arm_control.model_based import protocol, weights
from arm_urdf.description import load, parse
from arm_urdf.model import UrdfArm
from urdf_samples import URDF_DIR, joint, links, robot, transmission

FLEX1 = UrdfArm(load(URDF_DIR / "flex1.urdf"))


class Fake:
    """Two links: a (elastic, its rotor published third) and b (rigid); no URDF behind it."""
    joint_names = ("a", "b", "ra")
    motor_names = ("ma", "mb")
    link_count, rotor_count = 2, 1
    motor_joint, motor_rotor = (0, 1), (2, None)
    torque_per_current = np.array([2.0, 4.0])
    rotor_inertia = np.array([0.5, 0.2])
    rotor_damping = np.array([0.01, 0.02])
    stiffness = np.array([50.0, 0.0])
    link_damping = np.array([0.1, 0.2])
    current_limits = np.array([10.0, np.inf])
    limits = SimpleNamespace(lower=np.array([-1.0, -2.0]), upper=np.array([1.0, 2.0]), velocity=np.array([3.0, 4.0]),
                             effort=np.array([np.nan, 12.0]))
    asked = []

    def mass(self, q):
        return np.array([[2.0, 0.3], [0.3, 1.0]])

    def gravity(self, q):
        return np.array([6.0, -8.0]) * np.asarray(q, dtype=float)

    def equilibrium(self, q):
        q = np.asarray(q, dtype=float)
        g = self.gravity(q)
        return np.array([q[0], 0.0, q[1], 0.0, q[0] + g[0] / 50.0, 0.0]), g / self.torque_per_current

    def require_limits(self, fields):
        self.asked.append(tuple(fields))


def test_peak_torque_is_the_smaller_of_the_drive_and_the_joint():
    np.testing.assert_array_equal(weights.peak_torque(Fake()), [20.0, 12.0])
    assert weights.peak_torque(FLEX1)[0] == 13.0


def test_a_motor_without_a_peak_torque_is_named():
    fake = Fake()
    fake.current_limits = np.array([10.0, np.inf])
    fake.limits = SimpleNamespace(**{**vars(Fake.limits), "effort": np.array([np.nan, np.nan])})
    with pytest.raises(ValueError) as caught:
        weights.peak_torque(fake)
    assert str(caught.value) == ("motor 'mb': no peak torque to design with (allowed: a finite current_limit in "
                                 "<arm:motor> or an effort limit on its joint)")
    fake.limits = SimpleNamespace(**{**vars(Fake.limits), "effort": np.array([np.nan, 0.0])})
    with pytest.raises(ValueError, match="motor 'mb'"):
        weights.peak_torque(fake)
    fake.limits = SimpleNamespace(**{**vars(Fake.limits), "effort": np.array([np.nan, 0.5])})
    np.testing.assert_array_equal(weights.peak_torque(fake), [20.0, 0.5])


def test_position_scale_and_the_limits_it_asks_for():
    fake = Fake()
    fake.asked = []
    np.testing.assert_allclose(weights.position_scale(fake), [0.02, 0.04], rtol=1e-15)
    np.testing.assert_allclose(weights.position_scale(fake, 0.1), [0.2, 0.4], rtol=1e-15)
    assert fake.asked == [("lower", "upper")] * 2
    assert weights.POSITION_FRACTION == 0.01 and weights.INTEGRAL_TIME == 1.0 and weights.ELASTIC_SEPARATION == 0.2


def test_every_published_joint_belongs_to_a_link():
    np.testing.assert_array_equal(weights.published_link(Fake()), [0, 1, 0])
    arm = SimpleNamespace(link_count=3, motor_joint=(0, 2, 1), motor_rotor=(4, None, 3))
    np.testing.assert_array_equal(weights.published_link(arm), [0, 1, 2, 1, 0])


def test_brysons_rule():
    fake = Fake()
    fake.asked = []
    Q, R = weights.bryson(fake)
    # the links a and b: 1 % of their ranges 2 and 4, their velocity limits 3 and 4; the rotor ra: weight 0
    np.testing.assert_allclose(Q, np.diag([1 / 0.02 ** 2, 1 / 3.0 ** 2, 1 / 0.04 ** 2, 1 / 4.0 ** 2, 0.0, 0.0]),
                               rtol=1e-14)
    np.testing.assert_allclose(R, np.diag([1.0 / 10.0 ** 2, 1.0 / 3.0 ** 2]), rtol=1e-14)
    assert fake.asked[0] == ("lower", "upper", "velocity")
    Q, R = weights.bryson(FLEX1, 0.05)
    span = 0.05 * 2 * math.pi
    np.testing.assert_allclose(Q, np.diag([1 / span ** 2, 1 / 100, 0.0, 0.0]), rtol=1e-12)
    np.testing.assert_allclose(R, [[(2.6 / 13.0) ** 2]], rtol=1e-12)


def unseen_modes(A, Q) -> list:
    """The eigenvalues of A whose eigenvector v the weights do not see (Q v = 0): Hautus's test. None unseen
    is observability of (A, Q), more than the detectability the Riccati equation needs (the unstable modes
    seen)."""
    values, vectors = np.linalg.eig(A)
    return [lam for lam, v in zip(values, vectors.T) if np.linalg.norm(Q @ v) <= 1e-9 * np.linalg.norm(Q)]


ELASTIC_THEN_RIGID = robot(
    links("base", "a", "b") + joint("j", "base", "a") + joint("k", "a", "b")
    + transmission("j", "mj", '<arm:motor torque_constant="0.1" rotor_inertia="1e-4"/><arm:elastic stiffness="50"/>')
    + transmission("k", "mk", '<arm:motor torque_constant="0.1" rotor_inertia="1e-4"/>'))


@pytest.mark.parametrize("arm, pose", [(FLEX1, [0.3]), (UrdfArm(parse(ELASTIC_THEN_RIGID)), [0.6, -0.4])])
def test_with_the_rotors_unweighted_the_links_still_see_every_mode(arm, pose):
    """The spring's pull k (θ − q) on the link makes every rotor mode move a weighted link state. Cut it (the
    link rows' rotor columns set to 0) and the rotors' modes go unseen: the test can tell."""
    A, _ = arm.linearise(*arm.equilibrium(pose))
    Q, _ = weights.bryson(arm)
    assert unseen_modes(A, Q) == []
    cut = A.copy()
    cut[1:2 * arm.link_count:2, 2 * arm.link_count:] = 0.0
    assert len(unseen_modes(cut, Q)) == 2 * arm.rotor_count


def test_stiffened_springs_tend_to_the_rigid_design():
    """One specification for both: flex1 with its spring stiffened to 1e6 N·m/rad (its rotor then rides on the
    link) and flex1 with a rigid gear, each designed by the rule, have the same slow closed-loop poles, the
    rigid design's (measured: 7e-4 apart at 1e6, 5.2 at the real 100 N·m/rad). Weighting the rotors as their
    links, the stiff limit is another design, its slow poles 6 rad/s away."""
    from arm_control.model_based.lqr import Lqr
    text = (URDF_DIR / "flex1.urdf").read_text(encoding="utf-8")
    rigid = Lqr(UrdfArm(parse(text.replace('<arm:elastic stiffness="100"/>', ""))), [0.3])
    assert rigid.model.rotor_count == 0
    stiff = UrdfArm(load(URDF_DIR / "flex1.urdf"), overrides={"motor.stiffness": 1e6})
    elastic = Lqr(stiff, [0.3])

    def slow(law):
        return np.sort_complex(np.array(sorted(law.poles, key=abs)[:2]))

    np.testing.assert_allclose(slow(elastic), np.sort_complex(rigid.poles), atol=1e-2)
    doubled = elastic.Q.copy()
    doubled[2:, 2:] = doubled[:2, :2]
    assert np.abs(slow(Lqr(stiff, [0.3], Q=doubled)) - np.sort_complex(rigid.poles)).max() > 1.0


def test_the_bandwidth_rule_and_its_cap_on_elastic_joints():
    np.testing.assert_allclose(weights.joint_inertias(Fake(), None), [2.5, 1.0], rtol=1e-15)
    omega = weights.bandwidths(Fake(), None)
    np.testing.assert_allclose(omega, [0.2 * math.sqrt(50.0 / 2.0), math.sqrt(12.0 / (1.0 * 0.04))], rtol=1e-14)
    loose = Fake()
    loose.stiffness = np.array([1e6, 0.0])
    np.testing.assert_allclose(weights.bandwidths(loose, None, 0.5),
                               [math.sqrt(20.0 / (2.5 * 1.0)), math.sqrt(12.0 / (1.0 * 2.0))], rtol=1e-14)
    soft = Fake()
    soft.stiffness = np.array([0.5, 0.0])
    assert weights.bandwidths(soft, None)[0] == pytest.approx(0.2 * math.sqrt(0.5 / 2.0), rel=1e-14)
    flex1 = weights.bandwidths(FLEX1, [0.3])
    assert flex1[0] == pytest.approx(0.2 * math.sqrt(100.0 / 0.1), rel=1e-12)


def test_the_protocols_helpers():
    fake = Fake()
    np.testing.assert_array_equal(protocol.motor_positions(fake), [2, 1])
    x = np.arange(6.0)
    np.testing.assert_array_equal(protocol.link_positions(x, fake), [0.0, 2.0])
    np.testing.assert_array_equal(protocol.link_velocities(x, fake), [1.0, 3.0])
    np.testing.assert_allclose(protocol.gravity_current(fake, [1.0, 0.5]), [6.0 / 2.0, -4.0 / 4.0], rtol=1e-15)


def test_the_reference_state_carries_the_twist_and_the_links_velocities():
    fake = Fake()
    np.testing.assert_allclose(protocol.reference_state(fake, [0.5, 0.25]), [0.5, 0, 0.25, 0, 0.5 + 3.0 / 50.0, 0],
                               rtol=1e-15)
    np.testing.assert_allclose(protocol.reference_state(fake, [0.5, 0.25], [1.5, -2.0]),
                               [0.5, 1.5, 0.25, -2.0, 0.56, 1.5], rtol=1e-15)
    x = protocol.reference_state(FLEX1, [0.7], [0.2])
    assert x[2] == pytest.approx(0.7 + 2.943 * math.sin(0.7) / 100.0, rel=1e-12) and x[3] == 0.2


def test_a_given_bandwidth_is_one_for_every_motor_or_one_per_motor():
    np.testing.assert_array_equal(weights.given_bandwidths(Fake(), 5.0), [5.0, 5.0])
    np.testing.assert_array_equal(weights.given_bandwidths(Fake(), [7.0]), [7.0, 7.0])
    given = [3.0, 4.0]
    omega = weights.given_bandwidths(Fake(), given)
    np.testing.assert_array_equal(omega, [3.0, 4.0])
    omega[0] = 9.0                                          # a copy of its own, writable
    assert given == [3.0, 4.0]


@pytest.mark.parametrize("bandwidth", [[1.0, 2.0, 3.0], [], [[1.0, 2.0], [3.0, 4.0]]])
def test_another_count_of_bandwidths_names_the_setting_and_the_motors(bandwidth):
    from arm_common.parameters import ParameterError
    with pytest.raises(ParameterError) as caught:
        weights.given_bandwidths(Fake(), bandwidth)
    assert caught.value.name == "bandwidth"
    assert str(caught.value) == (f"parameter 'bandwidth' = {np.ravel(bandwidth).tolist()} is invalid: allowed one "
                                 "value, or 2 (one per motor: ma, mb), or [] for the rule's")
