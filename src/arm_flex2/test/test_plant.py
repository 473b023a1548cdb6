"""flex2 as the simulator runs it (arm_flex2.plant): the model's state over one control period, the compiled
stepper loaded at construction, and what /joint_states carries."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from arm_common.motor_law import MotorLaw
from arm_flex2 import model as fm
from arm_flex2.gains import PUBLISHED_K
from arm_flex2.plant import FLEX2_SIM_PARAMETERS, Flex2Plant, plant_from_config
from arm_flex2.references import reference

# The parameter reference's rows (docs/parameters.md, section 'flex2: sim'): what users read of each parameter.
SIM_ROWS = """
| `substeps` | int | `10` |  | [1, 10000] | exponential-Euler sub-steps per control period |  |
"""

OTHER = dict(m1=1.5, m2=0.7, L1=0.9, L2=0.6, k_t=0.9, k_s=430.0, b_s=480.0)


def radau(p, x, law, period):
    """The same period integrated by an implicit Runge-Kutta method at a tight tolerance (the reference)."""
    f = fm.derivative_function(p)
    solution = solve_ivp(lambda t, z: f(z, law.current_at(z, t)), (0.0, period), x, method="Radau", rtol=1e-11,
                         atol=1e-12)
    return solution.y[:, -1]


def error(plant, x, law):
    """The step's largest error against the reference integration, relative to max(|x_i|, 1)."""
    exact = radau(plant.params, x, law, plant.period)
    return np.max(np.abs(plant.step(x, law) - exact) / np.maximum(np.abs(exact), 1.0))


@pytest.mark.parametrize("variant", fm.VARIANTS)
def test_a_held_current_steps_the_model_over_the_period(variant):
    """Exponential Euler converges to the flow: 10 sub-steps within 1e-4, ten times as many a hundredfold closer."""
    p = fm.Flex2Params(variant=variant, **OTHER)
    x = np.array([0.9, 0.5, 1.4, -0.3, 0.95, 0.2, 1.3, 0.1])
    law = MotorLaw(current=np.array([20.0, -5.0]))
    coarse, fine = error(Flex2Plant(p, 1e-3, 10), x, law), error(Flex2Plant(p, 1e-3, 100), x, law)
    assert coarse < 1e-4 and fine < coarse / 50


def test_a_policy_law_is_integrated_with_the_plant_over_the_period():
    p = fm.Flex2Params()
    plant = Flex2Plant(p, 1e-3, 10)
    x_ref, rate = reference("rotating", 2.0)
    law = MotorLaw(current=np.array([3.0, 1.0]), gain=PUBLISHED_K, reference=x_ref, reference_rate=rate)
    x = x_ref + np.array([0.01, 0.0, -0.02, 0.0, 0.01, 0.0, -0.02, 0.0])
    coarse, fine = error(plant, x, law), error(Flex2Plant(p, 1e-3, 100), x, law)
    assert coarse < 1e-4 and fine < coarse / 50
    assert plant.statistics() == {"jacobian_updates": plant.stepper.jacobian_updates}
    assert plant.statistics()["jacobian_updates"] > 0


def test_the_compiled_steps_of_every_kind_of_law_are_loaded_at_construction():
    from arm_flex2 import kernel
    Flex2Plant(fm.Flex2Params(), 1e-3, 10)
    # zoh (no gain), policy without and with a ramp: three signatures of the compiled step.
    assert len(kernel.step.signatures) >= 3


def test_the_plant_starts_at_rest_at_zero_and_runs_zoh_and_policy():
    plant = Flex2Plant(fm.Flex2Params(), 2e-3, 4)
    assert np.array_equal(plant.initial_state(), np.zeros(8)) and plant.initial_state() is not plant.initial_state()
    assert plant.supports_policy is True and plant.period == 2e-3
    assert plant.joint_names == ("link1", "link2", "motor1", "motor2") and plant.motor_names == ("motor1", "motor2")


def test_the_measurement_is_positions_velocities_spring_torques_and_motor_torques():
    p = fm.Flex2Params(**OTHER)
    x = np.array([0.1, 0.2, 0.3, 0.4, 0.15, 0.5, 0.25, -0.7])      # no difference of ±1 (b·1 = b/1)
    positions, velocities, effort = Flex2Plant(p, 1e-3, 10).measure(x, np.array([2.0, -3.0]))
    assert np.array_equal(positions, x[0::2]) and np.array_equal(velocities, x[1::2])
    spring = [p.b_s * (0.5 - 0.2) + p.k_s * (0.15 - 0.1), p.b_s * (-0.7 - 0.4) + p.k_s * (0.25 - 0.3)]
    assert np.allclose(effort, spring + [p.k_t * 2.0, -p.k_t * 3.0], rtol=1e-14)


def test_a_plant_from_the_sims_parameters():
    plant = plant_from_config({"Ts": 5e-4, "substeps": 4, "k_s": 480.0, "variant": "physical", "m2": 0.5})
    assert plant.params == fm.Flex2Params(k_s=480.0, variant="physical", m2=0.5) and plant.period == 5e-4
    x, law = np.full(8, 0.1), MotorLaw(current=np.array([1.0, 1.0]))
    assert error(plant, x, law) < 1e-4
    assert np.array_equal(plant.step(x, law), Flex2Plant(plant.params, 5e-4, 4).step(x, law))   # its sub-steps
    assert not np.array_equal(plant.step(x, law), Flex2Plant(plant.params, 5e-4, 5).step(x, law))


def test_the_sims_parameters_are_the_model_and_its_sub_steps(parameter_reference):
    from arm_flex2.parameters import FLEX2_MODEL_PARAMETERS
    assert FLEX2_SIM_PARAMETERS[:-1] == FLEX2_MODEL_PARAMETERS      # the model's rows: test_parameters.py
    parameter_reference(FLEX2_SIM_PARAMETERS[-1:], SIM_ROWS, "flex2: sim")
