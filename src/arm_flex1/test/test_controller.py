"""flex1's controller (arm_flex1.controller): the LQR about the set point and the current that holds it there."""
import math

import numpy as np
import pytest

from arm_common.parameters import validate
from arm_flex1.controller import FLEX1_CONTROLLER_PARAMETERS, controller_from_config, design
from arm_flex1.model import Flex1Params, linearise

PARAMS = Flex1Params()

# The parameter reference's rows (docs/parameters.md, section 'flex1: flex1_controller'): what users read of each parameter.
CONTROLLER_ROWS = """
| `setpoint` | float | `1` | rad | [-3.2, 3.2] | link angle to hold, from hanging down |  |
| `Q` | float_array | `[100, 1, 1, 0.01]` | 1/rad², s²/rad² | length 4, each in [0, 1e+12] | LQR state weights: the diagonal of Q for (q1, q̇1, q2, q̇2) |  |
| `R` | float | `1` | 1/A² | [1e-12, 1e+12] | LQR weight of the current |  |
"""



@pytest.mark.parametrize("setpoint", [0.0, 1.0, 2.5])
def test_the_lqr_closed_loop_is_stable(setpoint):
    law = design(PARAMS, setpoint, [100.0, 1.0, 1.0, 0.01], 1.0)
    A, B = linearise(PARAMS, setpoint)
    poles = np.linalg.eigvals(A - B @ law.K[None, :])
    assert np.max(poles.real) < 0
    assert np.allclose(np.sort_complex(poles), np.sort_complex(law.poles))


def test_the_law_holds_the_set_point_with_the_feedforward_current():
    law, info = controller_from_config(validate(FLEX1_CONTROLLER_PARAMETERS, {"setpoint": 1.2}))
    assert law.current(law.x_star) == law.i_star == pytest.approx(PARAMS.MgL * math.sin(1.2) / PARAMS.k_t)
    assert info["K"] == law.K.tolist() and info["setpoint"] == 1.2


def test_weights_that_leave_a_mode_undamped_are_refused():
    # Without friction and with Q = 0, python-control answers K = 0: both oscillations stay undamped.
    with pytest.raises(ValueError, match="no stabilising LQR"):
        design(Flex1Params(b=0.0, b_link=0.0), 1.0, [0.0, 0.0, 0.0, 0.0], 1.0)


def test_the_gain_solves_the_riccati_equation_of_the_linearisation():
    """K = R⁻¹ Bᵀ P, P the stabilising solution of Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0 (scipy's solver here)."""
    from scipy.linalg import solve_continuous_are
    Q, R = [50.0, 2.0, 3.0, 0.1], 0.5
    law = design(PARAMS, 1.3, Q, R)
    A, B = linearise(PARAMS, 1.3)
    P = solve_continuous_are(A, B, np.diag(Q), np.array([[R]]))
    assert np.allclose(law.K, (B.T @ P / R).ravel(), rtol=1e-8)
    assert law.K.shape == (4,) and law.K.flags["C_CONTIGUOUS"]
    x_star, i_star = law.x_star, law.i_star
    assert np.allclose(x_star, [1.3, 0.0, 1.3 + PARAMS.MgL * math.sin(1.3) / PARAMS.k, 0.0], rtol=1e-15)
    assert i_star == pytest.approx(PARAMS.MgL * math.sin(1.3) / PARAMS.k_t, rel=1e-15)


def test_the_current_is_the_held_current_less_the_gain_on_the_deviation():
    law = design(PARAMS, 0.5, [100.0, 1.0, 1.0, 0.01], 1.0)
    x = np.array([0.4, 0.3, 0.6, -0.1])
    assert law.current(x) == pytest.approx(law.i_star - float(law.K @ (x - law.x_star)), rel=1e-15)
    assert isinstance(law.current(x), float)


def test_the_design_record_is_what_the_run_used():
    law, info = controller_from_config(validate(FLEX1_CONTROLLER_PARAMETERS, {"setpoint": -0.4, "R": 2.0}))
    assert info == {"controller": "lqr_gravity_ff", "setpoint": -0.4, "K": law.K.tolist(),
                    "Q": [100.0, 1.0, 1.0, 0.01], "R": 2.0, "x_star": law.x_star.tolist(), "i_star": law.i_star,
                    "closed_loop_poles": [[float(z.real), float(z.imag)] for z in law.poles]}
    # The model of the configuration, not the default one.
    stiffer, _ = controller_from_config(validate(FLEX1_CONTROLLER_PARAMETERS, {"setpoint": -0.4, "R": 2.0, "k": 400.0}))
    assert not np.allclose(stiffer.K, law.K) and stiffer.x_star[2] != law.x_star[2]


def test_weights_without_a_riccati_solution_are_refused_naming_them():
    with pytest.raises(ValueError, match=r"^no LQR solution for Q = \[1\.0, 1\.0, 1\.0, 1\.0\], R = 0\.0: "):
        design(PARAMS, 1.0, [1.0, 1.0, 1.0, 1.0], 0.0)


def test_a_lightly_damped_mode_left_on_the_axis_is_refused_within_rounding():
    # b = 1e-9: python-control leaves the link's mode at −1e-9 rad/s, within 1e-8 of the largest pole: refused.
    with pytest.raises(ValueError, match=r"^no stabilising LQR for Q = \[0\.0, 0\.0, 0\.0, 0\.0\], R = 1\.0: "
                                         r"closed-loop poles \[.*\] \(weigh every undamped mode\)$"):
        design(Flex1Params(b=1e-9, b_link=0.0), 1.0, [0.0, 0.0, 0.0, 0.0], 1.0)


def test_the_state_is_interleaved_from_positions_and_velocities():
    from arm_flex1.controller import state_of
    assert np.array_equal(state_of([1.0, 2.0], [3.0, 4.0]), [1.0, 3.0, 2.0, 4.0])


def test_the_controllers_parameters_are_the_model_the_set_point_and_the_weights(parameter_reference):
    from arm_flex1.model import FLEX1_MODEL_PARAMETERS
    assert FLEX1_CONTROLLER_PARAMETERS[:len(FLEX1_MODEL_PARAMETERS)] == FLEX1_MODEL_PARAMETERS
    assert [p.name for p in FLEX1_CONTROLLER_PARAMETERS[len(FLEX1_MODEL_PARAMETERS):]] == ["setpoint", "Q", "R"]
    parameter_reference(FLEX1_CONTROLLER_PARAMETERS[len(FLEX1_MODEL_PARAMETERS):], CONTROLLER_ROWS,
                        "flex1: flex1_controller")
