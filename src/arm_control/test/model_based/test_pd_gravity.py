"""PD with gravity compensation: gains from the model, the law term by term, and the closed loop settling on
the reference, elastic (flex1) and rigid (rrr)."""
import json
import math

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_control.model_based import weights
from arm_control.model_based.pd_gravity import PdGravity
from arm_control.model_based.protocol import reference_state
from arm_urdf.description import load
from arm_urdf.model import UrdfArm
from arm_urdf.plant import UrdfPlant
from urdf_samples import URDF_DIR

FLEX1 = UrdfArm(load(URDF_DIR / "flex1.urdf"))
RRR = UrdfArm(load(URDF_DIR / "rrr.urdf"))


def settle(arm, law, x_ref, x, seconds):
    plant = UrdfPlant(arm, 1e-3, 2)
    for _ in range(int(seconds * 1000)):
        x = plant.step(x, MotorLaw(current=law.current(x, x_ref)))
    return x


def test_the_gains_are_a_second_order_loop_on_each_motors_inertia():
    law = PdGravity(RRR, [0.3, 0.4, -0.2], bandwidth=[10.0, 20.0, 30.0], damping_ratio=0.7)
    J = np.diag(RRR.mass([0.3, 0.4, -0.2]))
    np.testing.assert_allclose(law.Kp, J * [100.0, 400.0, 900.0], rtol=1e-14)
    np.testing.assert_allclose(law.Kd, 2 * 0.7 * J * [10.0, 20.0, 30.0], rtol=1e-14)
    elastic = PdGravity(FLEX1, [0.0], bandwidth=5.0)
    assert elastic.Kp[0] == pytest.approx((0.1 + 0.034) * 25.0 / 2.6, rel=1e-12)
    assert elastic.Kd[0] == pytest.approx(2 * 1.0 * 5.0 * (0.1 + 0.034) / 2.6, rel=1e-12)
    np.testing.assert_array_equal(PdGravity(RRR, [0, 0, 0], bandwidth=4.0).bandwidth, [4.0, 4.0, 4.0])


def test_the_default_bandwidth_is_the_models_rule():
    q = [0.3, 0.4, -0.2]
    np.testing.assert_array_equal(PdGravity(RRR, q).bandwidth, weights.bandwidths(RRR, np.array(q)))
    np.testing.assert_array_equal(PdGravity(RRR, q, position_fraction=0.1).bandwidth,
                                  weights.bandwidths(RRR, np.array(q), 0.1))
    assert PdGravity(FLEX1, [0.0]).bandwidth[0] == pytest.approx(0.2 * math.sqrt(1000.0), rel=1e-12)


def test_the_law_on_the_motors_position_plus_gravity_at_the_reference():
    law = PdGravity(FLEX1, [0.0], bandwidth=5.0)
    x, x_ref = np.array([0.2, 0.1, 0.25, -0.3]), reference_state(FLEX1, [0.6], [0.05])
    expected = (2.943 * math.sin(0.6) / 2.6 + law.Kp[0] * (x_ref[2] - 0.25) + law.Kd[0] * (0.05 + 0.3))
    assert law.current(x, x_ref)[0] == pytest.approx(expected, rel=1e-12)
    rigid = PdGravity(RRR, [0, 0, 0], bandwidth=3.0)
    x, x_ref = np.arange(6.0) * 0.1, np.arange(6.0)[::-1] * 0.1
    np.testing.assert_allclose(rigid.current(x, x_ref),
                               RRR.gravity(x_ref[0::2]) + rigid.Kp * (x_ref[0::2] - x[0::2])
                               + rigid.Kd * (x_ref[1::2] - x[1::2]), rtol=1e-13)


def test_an_elastic_link_settles_on_its_reference():
    law = PdGravity(FLEX1, [1.0])
    x = settle(FLEX1, law, reference_state(FLEX1, [1.0]), np.zeros(4), 5.0)
    assert abs(x[0] - 1.0) < 1e-6 and abs(x[1]) < 1e-5


def test_a_rigid_arm_settles_on_its_reference():
    q_ref = np.array([0.5, -0.4, 0.3])
    law = PdGravity(RRR, q_ref)
    x = settle(RRR, law, reference_state(RRR, q_ref), RRR.state(q_ref + 0.1), 2.0)
    assert np.abs(x[0::2] - q_ref).max() < 1e-6


def test_the_design_record():
    record = PdGravity(FLEX1, [0.5], bandwidth=5.0, damping_ratio=0.8).record()
    assert json.loads(json.dumps(record, allow_nan=False)) == record
    assert record["law"] == "pd_gravity" and record["motors"] == ["motor"]
    assert record["bandwidth"] == [5.0] and record["damping_ratio"] == 0.8 and record["bandwidth_given"] is True
    assert record["q_design"] == [0.5] and record["position_fraction"] == 0.01
    assert record["Kp"][0] == pytest.approx(0.134 * 25 / 2.6, rel=1e-12)
    assert record["Kd"][0] == pytest.approx(2 * 0.8 * 5 * 0.134 / 2.6, rel=1e-12)
    assert PdGravity(FLEX1, [0.5]).record()["bandwidth_given"] is False


def test_a_bandwidth_per_motor_of_another_count_is_refused_naming_it():
    from arm_common.parameters import ParameterError
    with pytest.raises(ParameterError, match=r"^parameter 'bandwidth' = \[1.0, 2.0\] is invalid: allowed one value, "
                                             r"or 3 \(one per motor: motor1, motor2, motor3\)"):
        PdGravity(RRR, [0.0, 0.0, 0.0], bandwidth=[1.0, 2.0])
