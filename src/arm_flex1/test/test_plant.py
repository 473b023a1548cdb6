"""flex1 as the simulator runs it (arm_flex1.plant): RK4 sub-steps of the model with the step's current held, and
what /joint_states carries."""
import numpy as np

from arm_common.motor_law import MotorLaw
from arm_flex1.model import Flex1Params, derivative, energy
from arm_flex1.plant import Flex1Plant


# The parameter reference's rows (docs/parameters.md, section 'flex1: sim'): what users read of each parameter.
SIM_ROWS = """
| `x0` | float_array | `[0, 0, 0, 0]` | rad, rad/s | length 4, each in [-100, 100] | initial state (q1, q̇1, q2, q̇2); hanging at rest by default |  |
| `substeps` | int | `10` |  | [1, 100000] | RK4 sub-steps per control period |  |
"""


def run_open_loop(plant, x, current, steps):
    law = MotorLaw(current=np.array([current]))
    xs = [x]
    for _ in range(steps):
        x = plant.step(x, law)
        xs.append(x)
    return np.array(xs)


def rk4_by_hand(p, x, i, h, n):
    """The classical fourth-order Runge-Kutta scheme, n steps of h, on the model's equations written here."""
    def f(z):
        q1, w1, q2, w2 = z
        return np.array([w1, -(p.b_link * w1 + p.M * p.g * p.L * np.sin(q1) + p.k * (q1 - q2)) / p.I,
                         w2, (p.k_t * i - p.b * w2 + p.k * (q1 - q2)) / p.J])
    for _ in range(n):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_the_measurement_is_positions_velocities_the_spring_torque_and_the_motor_torque():
    p = Flex1Params()
    x = np.array([0.5, 1.5, 0.3, -2.0])
    positions, velocities, effort = Flex1Plant(p, 1e-3, 10).measure(x, np.array([0.8]))
    assert np.array_equal(positions, [0.5, 0.3]) and np.array_equal(velocities, [1.5, -2.0])
    assert np.allclose(effort, [p.k * (0.3 - 0.5), p.k_t * 0.8], rtol=1e-15)
    assert Flex1Plant(p, 1e-3, 10).measure(x, [2])[2][1] == p.k_t * 2


def test_the_plant_starts_where_it_is_told_and_hangs_at_rest_by_default():
    plant = Flex1Plant(Flex1Params(), 1e-3, 10, x0=(0.1, 0.2, 0.3, 0.4))
    assert np.array_equal(plant.initial_state(), [0.1, 0.2, 0.3, 0.4])
    assert plant.initial_state() is not plant.initial_state()
    assert np.array_equal(Flex1Plant(Flex1Params(), 1e-3, 10).initial_state(), np.zeros(4))
    assert plant.joint_names == ("link", "motor") and plant.motor_names == ("motor",)
    assert plant.supports_policy is False


def test_a_step_is_rk4_sub_steps_of_the_period_with_the_current_held():
    p = Flex1Params(I=0.2, J=0.05, k=90.0, M=1.5, L=0.4, b=0.03, b_link=0.02)
    x = np.array([0.7, -1.2, 0.4, 2.5])
    law = MotorLaw(current=np.array([1.7]))
    for period, substeps in ((1e-3, 10), (2e-3, 3)):
        stepped = Flex1Plant(p, period, substeps).step(x, law)
        assert np.allclose(stepped, rk4_by_hand(p, x, 1.7, period / substeps, substeps), rtol=1e-13, atol=1e-15)
    # and it is the flow of the model: a tight Runge-Kutta solution over the same period
    from scipy.integrate import solve_ivp
    exact = solve_ivp(lambda t, z: derivative(p, z, 1.7), (0, 1e-3), x, method="DOP853", rtol=1e-13,
                      atol=1e-14).y[:, -1]
    assert np.allclose(Flex1Plant(p, 1e-3, 10).step(x, law), exact, rtol=1e-10, atol=1e-12)


def test_a_plant_from_the_sims_parameters(parameter_reference):
    from arm_flex1.plant import FLEX1_SIM_PARAMETERS, plant_from_config
    plant = plant_from_config({"Ts": 2e-3, "substeps": 4, "x0": [0.1, 0.0, 0.0, 0.0], "k": 80.0, "system": "flex1"})
    assert plant.params == Flex1Params(k=80.0) and np.array_equal(plant.initial_state(), [0.1, 0, 0, 0])
    law = MotorLaw(current=np.array([0.5]))
    assert np.array_equal(plant.step(np.ones(4), law), Flex1Plant(Flex1Params(k=80.0), 2e-3, 4).step(np.ones(4), law))
    from arm_flex1.model import FLEX1_MODEL_PARAMETERS
    assert FLEX1_SIM_PARAMETERS[:-2] == FLEX1_MODEL_PARAMETERS      # the model's rows: test_model.py
    parameter_reference(FLEX1_SIM_PARAMETERS[-2:], SIM_ROWS, "flex1: sim")


def test_energy_is_conserved_without_friction_or_current():
    p = Flex1Params(b=0.0, b_link=0.0)
    xs = run_open_loop(Flex1Plant(p, 1e-3, 10), np.array([0.8, 0.0, 0.3, 0.0]), 0.0, 2000)
    e = np.array([energy(p, x) for x in xs])
    assert np.ptp(xs[:, 0]) > 0.5              # it swings: the energy moves between gravity, spring and motion
    assert np.max(np.abs(e - e[0])) < 1e-9 * e[0]


def test_friction_only_takes_energy_away():
    p = Flex1Params(b=0.05, b_link=0.02)
    xs = run_open_loop(Flex1Plant(p, 1e-3, 10), np.array([0.8, 0.0, 0.3, 0.0]), 0.0, 2000)
    e = np.array([energy(p, x) for x in xs])
    assert np.all(np.diff(e) <= 1e-12) and e[-1] < 0.5 * e[0]
