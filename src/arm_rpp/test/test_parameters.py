"""arm_rpp.parameters: the model's schema as docs/rpp.md and docs/parameters.md state it, and the layout of the
measured state on /joint_states (each joint's position and velocity, the printed models' extra states after)."""
import numpy as np
import pytest

from arm_common.parameters import ParameterError, validate
from arm_rpp.model import RppParams, RppPlant
from arm_rpp.parameters import MOTOR_NAMES, RPP_MODEL_PARAMETERS, measured_entries, state_from_measurement


def test_the_model_parameters():
    """docs/rpp.md: the transfer functions by default (eqs 20-22; the printed section 3.2 the alternative), and
    k_t = 1 per joint, so the current reads as the source's torque or force."""
    model, k_t = RPP_MODEL_PARAMETERS
    assert (model.name, model.default, model.choices) == ("model", "transfer_function",
                                                          ("transfer_function", "printed_state_space"))
    assert (k_t.name, k_t.default, k_t.unit, k_t.length) == ("k_t", [1.0, 1.0, 1.0], "N·m/A, N/A, N/A", 3)
    assert (k_t.min, k_t.max) == (1e-6, 1e6)
    with pytest.raises(ParameterError, match="'k_t'"):
        validate(RPP_MODEL_PARAMETERS, {"k_t": [1.0, 0.0, 1.0]})


@pytest.mark.parametrize("node", ["rpp_controller", "sim"])
def test_the_model_parameters_are_as_docs_parameters_md_publishes_them(published, node):
    rows, as_published = published
    table = rows(f"rpp: {node}")
    for p in RPP_MODEL_PARAMETERS:
        assert as_published(p) == table[p.name], p.name


def test_one_motor_per_joint():
    assert MOTOR_NAMES == ("motor1", "motor2", "motor3")


def test_the_transfer_function_state_is_three_position_velocity_pairs():
    plant = RppPlant(RppParams(model="transfer_function"))
    assert measured_entries(plant) == (("joint1", 0, 1), ("joint2", 2, 3), ("joint3", 4, 5))


def test_the_printed_models_extra_states_follow_the_joints():
    """Joint 1 and 3 have 4 states each (x3, ẋ3 = x4 after the position and velocity), joint 2 two."""
    plant = RppPlant(RppParams(model="printed_state_space"))
    assert measured_entries(plant) == (("joint1", 0, 1), ("joint2", 4, 5), ("joint3", 6, 7),
                                       ("joint1_aux", 2, 3), ("joint3_aux", 8, 9))


def test_a_joint_model_without_position_velocity_pairs_is_refused():
    class ThreeStates:
        def joint_slice(self, j):
            return slice(3 * j, 3 * j + 3)
    with pytest.raises(ValueError, match=r"^joint1: a 3-state joint model has no \(position, velocity\) layout$"):
        measured_entries(ThreeStates())


def test_the_state_is_rebuilt_from_the_entries_by_name_in_any_order():
    plant = RppPlant(RppParams(model="printed_state_space"))
    entries = measured_entries(plant)
    names = ["joint3_aux", "joint2", "joint1", "joint1_aux", "joint3"]
    position = [8.0, 4.0, 0.0, 2.0, 6.0]
    velocity = [9.0, 5.0, 1.0, 3.0, 7.0]
    np.testing.assert_array_equal(state_from_measurement(entries, names, position, velocity, plant.n_states),
                                  np.arange(10.0))
