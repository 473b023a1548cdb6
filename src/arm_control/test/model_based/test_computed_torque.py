"""Computed torque: the exact cancellation on a rigid arm, the rigid approximation on an elastic one, the
gains and their record."""
import json
import math

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_control.model_based import weights
from arm_control.model_based.computed_torque import ComputedTorque
from arm_control.model_based.protocol import reference_state
from arm_urdf.description import load, parse
from arm_urdf.model import UrdfArm
from arm_urdf.plant import UrdfPlant
from urdf_samples import MIXED, URDF_DIR

FLEX1 = UrdfArm(load(URDF_DIR / "flex1.urdf"))
RRR = UrdfArm(load(URDF_DIR / "rrr.urdf"))
RNG = np.random.default_rng(5)


@pytest.mark.parametrize("damped", [False, True])
def test_on_a_rigid_arm_the_errors_obey_the_designed_second_order(damped):
    arm = UrdfArm(load(URDF_DIR / "rrr.urdf"), overrides={"joint1.damping": 0.7, "joint3.damping": 0.2}) \
        if damped else RRR
    law = ComputedTorque(arm, [0, 0, 0], bandwidth=[4.0, 5.0, 6.0], damping_ratio=0.9)
    for _ in range(5):
        x, x_ref, a_ref = RNG.uniform(-2, 2, 6), RNG.uniform(-2, 2, 6), RNG.uniform(-1, 1, 3)
        accel = arm.derivative(x, law.current(x, x_ref, a_ref))[1::2]
        e, de = x_ref[0::2] - x[0::2], x_ref[1::2] - x[1::2]
        np.testing.assert_allclose(accel, a_ref + law.Kd * de + law.Kp * e, rtol=1e-10, atol=1e-10)
        no_feedforward = arm.derivative(x, law.current(x, x_ref))[1::2]
        np.testing.assert_allclose(no_feedforward, law.Kd * de + law.Kp * e, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(law.Kp, [16.0, 25.0, 36.0])
    np.testing.assert_allclose(law.Kd, [7.2, 9.0, 10.8])


def test_on_an_elastic_arm_it_is_the_rigid_approximation():
    law = ComputedTorque(FLEX1, [0.0], bandwidth=3.0)
    x, x_ref = np.array([0.4, 0.2, 0.45, 0.1]), np.array([0.9, -0.1, 0.95, -0.3])
    a = 2 * 3.0 * (-0.3 - 0.1) + 9.0 * (0.95 - 0.45) + 0.5       # on the rotor: collocated
    torque = (0.1 + 0.034) * a + 2.943 * math.sin(0.4) + 0.0 * 0.2 + 0.01 * 0.1
    assert law.torque(x, x_ref, [0.5])[0] == pytest.approx(torque, rel=1e-12)
    assert law.current(x, x_ref, [0.5])[0] == pytest.approx(torque / 2.6, rel=1e-12)
    assert law.record()["rigid_approximation"] is True


def test_the_rigid_approximation_holds_an_elastic_link():
    law = ComputedTorque(FLEX1, [1.0])
    plant, x_ref, x = UrdfPlant(FLEX1, 1e-3, 2), reference_state(FLEX1, [1.0]), np.zeros(4)
    for _ in range(5000):
        x = plant.step(x, MotorLaw(current=law.current(x, x_ref)))
    assert abs(x[0] - 1.0) < 1e-6


def test_the_gains_and_the_default_bandwidth():
    q = np.array([0.2, 0.3, 0.4])
    law = ComputedTorque(RRR, q)
    np.testing.assert_array_equal(law.bandwidth, weights.bandwidths(RRR, q))
    np.testing.assert_allclose(law.Kp, law.bandwidth ** 2, rtol=1e-15)
    np.testing.assert_allclose(law.Kd, 2.0 * law.bandwidth, rtol=1e-15)
    np.testing.assert_array_equal(ComputedTorque(RRR, q, position_fraction=0.2).bandwidth,
                                  weights.bandwidths(RRR, q, 0.2))
    np.testing.assert_array_equal(ComputedTorque(RRR, q, bandwidth=2.0).bandwidth, [2.0, 2.0, 2.0])


def test_every_motor_gets_its_own_joints_torque():
    arm = UrdfArm(parse(MIXED), default_reduction=30.0)
    law = ComputedTorque(arm, np.zeros(4), bandwidth=2.0)
    x, x_ref = RNG.uniform(-0.5, 0.5, 12), np.zeros(12)
    torque = law.torque(x, x_ref)
    np.testing.assert_allclose(law.current(x, x_ref), torque[list(arm.motor_joint)] / arm.torque_per_current)


def test_every_link_needs_a_motor():
    with pytest.raises(ValueError) as caught:
        ComputedTorque(UrdfArm(parse(MIXED)), np.zeros(4), bandwidth=1.0)
    assert str(caught.value) == ("computed torque needs a motor on every link: joint 'j3' is passive (allowed: a "
                                 "transmission on it, a default reduction, or another law)")


def test_the_design_record():
    record = ComputedTorque(RRR, [0, 0, 0], bandwidth=[2.0, 3.0, 4.0], damping_ratio=0.5).record()
    assert json.loads(json.dumps(record, allow_nan=False)) == record
    assert record["law"] == "computed_torque" and record["links"] == ["joint1", "joint2", "joint3"]
    assert record["Kp"] == [4.0, 9.0, 16.0] and record["Kd"] == [2.0, 3.0, 4.0]
    assert record["rigid_approximation"] is False and record["bandwidth_given"] is True
    assert record["q_design"] == [0.0, 0.0, 0.0] and record["damping_ratio"] == 0.5
    assert record["position_fraction"] == 0.01
    # s² + ζ 2ω s + ω²: −ζω ± jω√(1 − ζ²), the lower imaginary part first
    assert np.allclose(record["poles"][0], [[-1.0, -math.sqrt(3.0)], [-1.0, math.sqrt(3.0)]], rtol=1e-14)
    critical = ComputedTorque(RRR, [0, 0, 0], bandwidth=2.0).record()
    assert critical["poles"][1] == [[-2.0, 0.0], [-2.0, 0.0]] and critical["bandwidth"] == [2.0, 2.0, 2.0]


def test_a_bandwidth_per_motor_of_another_count_is_refused_naming_it():
    from arm_common.parameters import ParameterError
    with pytest.raises(ParameterError, match=r"^parameter 'bandwidth' = \[1.0, 2.0, 3.0, 4.0\] is invalid: allowed one "
                                             r"value, or 3 \(one per motor: motor1, motor2, motor3\)"):
        ComputedTorque(RRR, [0.0, 0.0, 0.0], bandwidth=[1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(ComputedTorque(RRR, [0.0, 0.0, 0.0], bandwidth=[2.0]).Kp, [4.0, 4.0, 4.0])
