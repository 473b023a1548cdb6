"""arm_rpp.plant: the simulator's plant carries the whole state of each joint model on /joint_states."""
import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_rpp.model import RppParams, RppPlant
from arm_rpp.parameters import MOTOR_NAMES, RPP_MODEL_PARAMETERS, measured_entries, state_from_measurement
from arm_rpp.plant import RPP_SIM_PARAMETERS, RppSimPlant, plant_from_config

TS = 1e-3


@pytest.mark.parametrize("model, names", [
    ("transfer_function", ("joint1", "joint2", "joint3")),
    ("printed_state_space", ("joint1", "joint2", "joint3", "joint1_aux", "joint3_aux")),
])
def test_joint_states_carry_the_whole_state(model, names):
    plant = RppSimPlant(RppParams(model=model), (1.0, 2.0, 3.0), TS)
    assert plant.joint_names == names and not plant.supports_policy
    x = np.random.default_rng(1).normal(size=plant.model.n_states)
    position, velocity, effort = plant.measure(x, np.array([1.0, 1.0, 1.0]))
    assert effort[:3].tolist() == [1.0, 2.0, 3.0] and np.all(np.isnan(effort[3:]))
    # Any order of the entries (by name), as a JointState may list them.
    order = np.arange(len(names))[::-1]
    back = state_from_measurement(measured_entries(plant.model), [names[i] for i in order], position[order],
                                  velocity[order], plant.model.n_states)
    assert np.array_equal(back, x)


def test_aux_entries_are_a_position_and_its_velocity():
    """ẋ3 = x4 in the printed joint 1 and 3 models: the aux entry is a (position, velocity) pair like a joint's."""
    plant = RppSimPlant(RppParams(model="printed_state_space"), (1.0, 1.0, 1.0), TS)
    for _, p, v in plant.entries:
        e = np.zeros(plant.model.n_states)
        e[v] = 1.0
        assert plant.model.derivative(e, np.zeros(3))[p] == 1.0




def test_the_period_and_motor_constants_of_the_configuration_reach_the_plant():
    plant = plant_from_config({"model": "printed_state_space", "k_t": [0.5, 2.0, 4.0], "Ts": 2e-3})
    assert plant.period == 2e-3 and plant.k_t.tolist() == [0.5, 2.0, 4.0]
    assert plant.model.params == RppParams(model="printed_state_space") and plant.motor_names == MOTOR_NAMES
    x = np.random.default_rng(2).normal(size=plant.model.n_states)
    current = np.array([1.0, -1.0, 0.5])
    expected = RppPlant(RppParams(model="printed_state_space")).step(x, np.array([0.5, -2.0, 2.0]), 2e-3)
    np.testing.assert_array_equal(plant.step(x, MotorLaw(current=current)), expected)
    np.testing.assert_array_equal(plant.initial_state(), np.zeros(10))


def test_a_motor_constant_per_motor():
    with pytest.raises(ValueError, match=r"^k_t must have 3 entries, got \[1\.0, 1\.0\]$"):
        RppSimPlant(RppParams(), [1.0, 1.0], TS)


def test_the_sim_takes_the_models_parameters():
    assert RPP_SIM_PARAMETERS == RPP_MODEL_PARAMETERS
