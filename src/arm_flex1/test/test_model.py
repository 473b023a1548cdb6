"""flex1's model (arm_flex1.model): the equilibrium on a set point, the linearisation, the energy, the parameters."""
import dataclasses
import math

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_flex1.model import Flex1Params, derivative, equilibrium, linearise
from arm_flex1.plant import Flex1Plant

PARAMS = Flex1Params()


def run_open_loop(plant, x, current, steps):
    law = MotorLaw(current=np.array([current]))
    xs = [x]
    for _ in range(steps):
        x = plant.step(x, law)
        xs.append(x)
    return np.array(xs)


# The parameter reference's rows (docs/parameters.md, section 'flex1: flex1_controller'): what users read of each parameter.
MODEL_ROWS = """
| `I` | float | `0.1` | kg·m² | [1e-09, 1e+06] | link inertia about the joint |  |
| `J` | float | `0.034` | kg·m² | [1e-09, 1e+06] | rotor inertia reflected to the link side (J_rotor·N²) |  |
| `k` | float | `100` | N·m/rad | [1e-06, 1e+09] | joint (spring) stiffness |  |
| `M` | float | `1` | kg | [0, 1e+06] | link mass |  |
| `L` | float | `0.3` | m | [0, 100] | distance from the joint to the link's centre of mass |  |
| `g` | float | `9.81` | m/s² | [0, 100] | gravity (0: a horizontal arm) |  |
| `k_t` | float | `2.6` | N·m/A | [1e-09, 1e+06] | torque constant on the link side (k_t,motor·N) |  |
| `b` | float | `0.01` | N·m·s/rad | [0, 1e+06] | motor viscous friction on the link side |  |
| `b_link` | float | `0` | N·m·s/rad | [0, 1e+06] | link viscous friction (Spong's model has none) |  |
"""

# docs/adding-a-system.md: the defaults and where each comes from.
CHOSEN = {"M": 1.0, "L": 0.3, "I": 0.1, "k": 100.0, "k_t": 0.026 * 100, "J": 3.4e-6 * 1e4, "b": 1e-6 * 1e4,
          "b_link": 0.0, "g": 9.81}


def test_the_default_arm_is_the_one_docs_adding_a_system_derives():
    assert {name: getattr(PARAMS, name) for name in CHOSEN} == pytest.approx(CHOSEN, rel=1e-12)
    assert PARAMS.MgL == pytest.approx(1.0 * 9.81 * 0.3, rel=1e-15)          # "M g L = 2.94 N·m"
    # "the link on a locked rotor swings at √((k + MgL)/I) = 32 rad/s, and holding it at 1 rad takes 0.95 A"
    A, _ = linearise(PARAMS, 0.0)
    assert -A[1, 0] == (PARAMS.k + PARAMS.MgL) / PARAMS.I and round(math.sqrt(-A[1, 0])) == 32
    assert equilibrium(PARAMS, 1.0)[1] == pytest.approx(0.95, abs=0.005)


def test_the_derivative_is_the_models_two_equations():
    """I q̈1 + b_link q̇1 + M g L sin q1 + k (q1 − q2) = 0,  J q̈2 + b q̇2 − k (q1 − q2) = k_t i."""
    p = Flex1Params(I=0.2, J=0.05, k=90.0, M=1.5, L=0.4, g=9.7, k_t=2.1, b=0.03, b_link=0.02)
    q1, w1, q2, w2, i = 0.7, -1.2, 0.4, 2.5, 1.7
    f = derivative(p, np.array([q1, w1, q2, w2]), i)
    assert f[0] == w1 and f[2] == w2
    assert p.I * f[1] + p.b_link * w1 + p.M * p.g * p.L * math.sin(q1) + p.k * (q1 - q2) == pytest.approx(0, abs=1e-12)
    assert p.J * f[3] + p.b * w2 - p.k * (q1 - q2) == pytest.approx(p.k_t * i, rel=1e-12)


def test_the_energy_is_kinetic_spring_and_gravity_zero_hanging_at_rest():
    from arm_flex1.model import energy
    p = Flex1Params(I=0.2, J=0.05, k=90.0, M=1.5, L=0.4)
    assert energy(p, np.zeros(4)) == 0.0
    q1, w1, q2, w2 = 0.7, -1.2, 0.4, 2.5
    expected = 0.5 * 0.2 * w1 ** 2 + 0.5 * 0.05 * w2 ** 2 + 0.5 * 90.0 * (q1 - q2) ** 2 + p.MgL * (1 - math.cos(q1))
    assert energy(p, np.array([q1, w1, q2, w2])) == pytest.approx(expected, rel=1e-14)
    # Along the flow, dE/dt is the current's power less what friction takes.
    x, i, h = np.array([q1, w1, q2, w2]), 1.3, 1e-6
    f = derivative(p, x, i)
    power = (energy(p, x + h * f) - energy(p, x - h * f)) / (2 * h)
    assert power == pytest.approx(p.k_t * i * w2 - p.b * w2 ** 2 - p.b_link * w1 ** 2, rel=1e-6)


def test_the_schema_declares_the_default_arm_and_is_the_users_reference(parameter_reference):
    from arm_flex1.model import FLEX1_MODEL_PARAMETERS
    assert {p.name: p.default for p in FLEX1_MODEL_PARAMETERS} == {f.name: getattr(PARAMS, f.name)
                                                                  for f in dataclasses.fields(Flex1Params)}
    parameter_reference(FLEX1_MODEL_PARAMETERS, MODEL_ROWS, "flex1: flex1_controller")
    parameter_reference(FLEX1_MODEL_PARAMETERS, MODEL_ROWS, "flex1: sim")


def test_a_model_from_a_configuration_takes_its_parameters_as_floats_and_ignores_the_rest():
    p = Flex1Params.from_config({"k": 80, "M": 2.0, "setpoint": 1.0, "Ts": 1e-3})
    assert p == Flex1Params(k=80.0, M=2.0) and isinstance(p.k, float)
    assert Flex1Params(M=2.0, g=10.0, L=0.5).MgL == 10.0


def test_the_names_of_the_joints_and_the_motor():
    from arm_flex1.model import JOINT_NAMES, MOTOR_NAMES
    assert JOINT_NAMES == ("link", "motor") and MOTOR_NAMES == ("motor",)


@pytest.mark.parametrize("q1_star", [-2.0, 0.0, 1.0, math.pi / 2, 3.0])
def test_the_equilibrium_holds(q1_star):
    x_star, i_star = equilibrium(PARAMS, q1_star)
    assert x_star[0] == q1_star and x_star[1] == x_star[3] == 0.0
    # The spring holds the link against gravity, the motor holds the spring.
    assert PARAMS.k * (x_star[2] - x_star[0]) == pytest.approx(PARAMS.MgL * math.sin(q1_star), abs=1e-12)
    assert np.max(np.abs(derivative(PARAMS, x_star, i_star))) < 1e-12
    xs = run_open_loop(Flex1Plant(PARAMS, 1e-3, 10), x_star, i_star, 1000)
    assert np.max(np.abs(xs - x_star)) < 1e-10


def test_the_linearisation_is_the_jacobian_of_the_model():
    q1_star = 0.7
    x_star, i_star = equilibrium(PARAMS, q1_star)
    A, B = linearise(PARAMS, q1_star)
    h = 1e-6
    numeric = np.column_stack([(derivative(PARAMS, x_star + h * e, i_star) - derivative(PARAMS, x_star - h * e, i_star))
                               / (2 * h) for e in np.eye(4)])
    assert np.allclose(A, numeric, rtol=1e-7, atol=1e-6)
    assert np.allclose(B[:, 0], (derivative(PARAMS, x_star, i_star + h) - derivative(PARAMS, x_star, i_star - h)) / (2 * h))
