"""Each motor's own values and shaft speed (arm_motor_drive.motors), without ROS."""
import numpy as np
import pytest

from arm_common.parameters import validate
from arm_motor_drive.motors import MotorSpeeds, motor_names, per_motor, speeds_from_config
from arm_motor_drive.parameters import DRIVER_PARAMETERS


def config(**values):
    return validate(DRIVER_PARAMETERS, values)


def test_the_motors_are_the_comma_separated_names_in_order():
    assert motor_names(config(motors="a,b,c")) == ("a", "b", "c")
    assert motor_names(config(motors="")) == ()
    assert motor_names(config(motors="a,,b,")) == ("a", "b")


def test_without_an_array_every_motor_gets_the_scalar():
    values = per_motor(config(motors="a,b,c", R_a=2.5), "R_a")
    assert values.tolist() == [2.5, 2.5, 2.5] and values.dtype == float


def test_an_array_gives_each_motor_its_own_value_in_the_motors_order():
    c = config(motors="a,b", R_a=2.5, motor_R_a=[0.5, 4.0], motor_k_b=[0.1, 0.02])
    assert per_motor(c, "R_a").tolist() == [0.5, 4.0]
    assert per_motor(c, "k_b").tolist() == [0.1, 0.02]
    assert per_motor(c, "L_a").tolist() == [0.002, 0.002]      # the scalar's default, for both


@pytest.mark.parametrize("values", [[1.0], [1.0, 2.0, 3.0]])
def test_an_array_of_another_length_names_the_parameter_and_what_is_allowed(values):
    with pytest.raises(ValueError) as err:
        per_motor(config(motors="a,b", motor_L_a=values), "L_a")
    assert str(err.value) == (f"parameter 'motor_L_a' = {values!r} is invalid: allowed 2 values, one per motor "
                              "(a, b), or [] (L_a for every motor)")


def test_the_motor_speed_is_the_reduction_times_its_joints_velocity():
    speeds = MotorSpeeds(("j1", "rotor2"), np.array([100.0, 0.5]))
    assert speeds.of([0.3, -4.0]).tolist() == [30.0, -2.0]
    assert speeds.of(np.array([0.0, 2.0])).tolist() == [0.0, 1.0]


def test_each_motors_joint_is_found_among_the_states_names():
    speeds = MotorSpeeds(("rotor2", "j1"), np.ones(2))
    assert speeds.indices(("j1", "j2", "rotor2")) == [2, 0]
    with pytest.raises(ValueError) as err:
        speeds.indices(["j1", "j2"])
    assert str(err.value) == "parameter 'motor_joints' names 'rotor2': allowed a joint of the state (j1, j2)"


def test_by_default_each_motor_follows_the_joint_of_its_own_name_without_reduction():
    speeds = speeds_from_config(config())     # flex2's: the rotors motor1, motor2 are joints of the state
    assert speeds.joints == ("motor1", "motor2") and speeds.reductions.tolist() == [1.0, 1.0]


def test_the_joints_and_reductions_given_are_each_motors():
    speeds = speeds_from_config(config(motors="m1,m2", motor_joints="link1,rotor2", reductions=[100.0, 50.0]))
    assert speeds.joints == ("link1", "rotor2") and speeds.reductions.tolist() == [100.0, 50.0]
    assert speeds.of([0.01, 0.02]).tolist() == [1.0, 1.0]


def test_joints_or_reductions_not_one_per_motor_name_the_parameter():
    with pytest.raises(ValueError) as err:
        speeds_from_config(config(motors="m1,m2", motor_joints="link1"))
    assert str(err.value) == ("parameter 'motor_joints' = 'link1' is invalid: allowed 2 joints, one per motor "
                              "(m1, m2), or '' (the motors' own names)")
    with pytest.raises(ValueError) as err:
        speeds_from_config(config(motors="m1,m2", reductions=[2.0, 3.0, 4.0]))
    assert str(err.value) == ("parameter 'reductions' = [2.0, 3.0, 4.0] is invalid: allowed 2 values, one per "
                              "motor (m1, m2), or [] (1 for every motor)")
    assert speeds_from_config(config(motors="m1", reductions=[3.0])).reductions.tolist() == [3.0]


def test_the_motor_speeds_are_immutable():
    import dataclasses
    speeds = MotorSpeeds(("j1",), np.ones(1))
    with pytest.raises(dataclasses.FrozenInstanceError):
        speeds.joints = ("j2",)
