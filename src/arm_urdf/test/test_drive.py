"""What the current driver gets of an arm's motors from its URDF (arm_urdf.drive): each actuator's <arm:motor>
values as written in the file, and the joint and reduction that turn it."""
import math

import pytest

pytest.importorskip("pinocchio")

from arm_urdf.description import parse  # noqa: E402
from arm_urdf.drive import driver_parameters, motor_joints  # noqa: E402
from arm_urdf.model import UrdfArm  # noqa: E402
from urdf_samples import MIXED  # noqa: E402

# m1 rigid on j1 (N = 50), m2 elastic on j2 (N = 80), m4 elastic on j4 (N = 10); m1 and m2 given an armature.
WIRED = (MIXED.replace('torque_constant="0.05"', 'torque_constant="0.05" resistance="0.7" inductance="0.0012"')
         .replace('torque_constant="0.04"', 'torque_constant="0.04" resistance="2.5" inductance="0.004"'))


@pytest.fixture(scope="module")
def arm():
    return UrdfArm(parse(WIRED, path="wired.urdf"))


def test_a_rigid_motor_turns_with_its_link_an_elastic_one_with_its_rotor(arm):
    assert arm.motor_names == ("m1", "m2", "m4")
    assert motor_joints(arm) == ("j1", "m2", "m4")


def test_the_driver_gets_each_motors_values_as_the_file_writes_them(arm):
    p = driver_parameters(arm)
    assert p["motor_joints"] == "j1,m2,m4"
    assert p["reductions"] == [50.0, 80.0, 10.0]
    assert p["motor_R_a"] == [0.7, 2.5, 1.0]                  # m4 without one: the schema's default, 1 Ω
    assert p["motor_L_a"] == [0.0012, 0.004, 0.002]           # and 0.002 H
    assert p["motor_k_b"] == [0.05, 0.04, 0.02]               # k_b = k_t in SI
    assert p["motor_current_limit"] == [20.0, 15.0, 5.0]


def test_an_actuator_without_our_motor_is_the_ideal_one_without_a_limit():
    bare = MIXED.replace('<arm:motor torque_constant="0.05" rotor_inertia="2e-5" viscous_friction="1e-5" '
                         'current_limit="20"/>', "")
    p = driver_parameters(UrdfArm(parse(bare, path="bare.urdf")))
    assert p["motor_k_b"][0] == 1.0 and p["motor_current_limit"][0] == math.inf and p["reductions"][0] == 50.0


def test_a_default_transmission_drives_its_link_through_the_default_reduction():
    bare = MIXED.split("  <transmission")[0] + "</robot>\n"
    arm = UrdfArm(parse(bare, path="bare.urdf"), default_reduction=30.0)
    p = driver_parameters(arm)
    assert p["motor_joints"] == "j1,j2,j3,j4" and p["reductions"] == [30.0] * 4
