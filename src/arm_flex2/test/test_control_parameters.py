"""The schemas of flex2's control nodes: each parameter as the users' reference states it, the model's
parameters in every node that holds the model, and the weights' defaults as docs/flex2-model.md gives them."""
import math

import numpy as np

from arm_flex2.control_parameters import FEEDFORWARD_PARAMETERS, LQR_PID_PARAMETERS, REFERENCE_PARAMETERS
from arm_flex2.parameters import FLEX2_MODEL_PARAMETERS


# The parameter reference's rows (docs/parameters.md, sections 'flex2: lqr_pid, feedforward, reference' and the
# rows every system's node shares, without the scenario's column): what users read of each parameter.
LQR_PID_ROWS = """
| `gains` | str | `published` |  | `published`, `lqr`, `dlqr` | feedback gain: chapter 3's K, continuous LQR, or dlqr at Ts |  |
| `integral` | bool | `false` |  |  | integral action on e1, e3, e5, e7 with the published K_i (pid_ff) |  |
| `command` | str | `policy` |  | `zoh`, `policy` | zoh: a current per step; policy: the law over the step |  |
| `Ts` | float | `0.001` | s | [1e-09, 0.1] | control period |
| `current_limit` | float | `.inf` | A | [0, ∞], or `.inf` (unlimited) | drive current limit, for anti-windup |
| `lqr_Q` | float_array | `[1e+09, 100, 1e+09, 100, 1e+09, 100, 1e+09, 100]` |  | length 8, each in [0, ∞] | state weights of gains=lqr (diag Q, e1…e8) **Live** (`ros2 param set` while it runs). |  |
| `lqr_R` | float_array | `[0.001, 0.001]` |  | length 2, each in [1e-12, ∞] | input weights of gains=lqr (diag R, motor 1, 2) **Live** (`ros2 param set` while it runs). |  |
| `dlqr_Q` | float_array | `[10000, 1, 10000, 1, 100, 0.01, 100, 0.01]` |  | length 8, each in [0, ∞] | state weights of gains=dlqr (diag Q, e1…e8) **Live** (`ros2 param set` while it runs). |  |
| `dlqr_R` | float_array | `[1, 1]` |  | length 2, each in [1e-12, ∞] | input weights of gains=dlqr (diag R, motor 1, 2) **Live** (`ros2 param set` while it runs). |  |
"""
FEEDFORWARD_ROWS = """
| `feedforward` | str | `published` |  | `published`, `physical` | eq 2.50 as printed, or the physical gravity current |  |
"""
REFERENCE_ROWS = """
| `reference` | str | `point` |  | `point`, `rotating` | reference trajectory |  |
| `set_point` | float_array | `[1.0471975511965976, 1.5707963267948966]` | rad | length 2, each in [-10, 10] | the link angles the reference holds (point: θ̃1, θ̃2; rotating: θ̃1, link 2 spins); the motors' follow them. Live: a change takes effect at the next step **Live** (`ros2 param set` while it runs). |  |
| `Ts` | float | `0.001` | s | [1e-09, 0.1] | control period: the reference of the next step is sent one step ahead |
"""


def by_name(schema):
    return {p.name: p for p in schema}


def test_every_parameter_is_the_users_reference(parameter_reference):
    model = len(FLEX2_MODEL_PARAMETERS)        # the model's rows: test_parameters.py
    assert LQR_PID_PARAMETERS[:model] == FEEDFORWARD_PARAMETERS[:model] == FLEX2_MODEL_PARAMETERS
    parameter_reference(LQR_PID_PARAMETERS[model:], LQR_PID_ROWS, "flex2: lqr_pid")
    parameter_reference(FEEDFORWARD_PARAMETERS[model:], FEEDFORWARD_ROWS, "flex2: feedforward")
    parameter_reference(REFERENCE_PARAMETERS, REFERENCE_ROWS, "flex2: reference")


def test_the_feedback_and_the_feedforward_hold_the_model_the_reference_does_not():
    model = [p.name for p in FLEX2_MODEL_PARAMETERS]
    assert [p.name for p in LQR_PID_PARAMETERS][:len(model)] == model
    assert [p.name for p in FEEDFORWARD_PARAMETERS] == model + ["feedforward"]
    assert not set(model) & set(by_name(REFERENCE_PARAMETERS))


def test_the_weights_default_to_the_texts_Q_and_R_and_to_the_sampled_design():
    """lqr: the text's Q, R (Q88 = 1e2, the value that reproduces K); dlqr: diag(1e4, 1, 1e4, 1, 1e2, 1e-2, 1e2,
    1e-2) and R = I (docs/flex2-model.md, "Gains")."""
    p = by_name(LQR_PID_PARAMETERS)
    assert p["lqr_Q"].default == [1e9, 1e2] * 4 and p["lqr_R"].default == [1e-3, 1e-3]
    assert p["dlqr_Q"].default == [1e4, 1.0, 1e4, 1.0, 1e2, 1e-2, 1e2, 1e-2] and p["dlqr_R"].default == [1.0, 1.0]
    assert all(p[n].live for n in ("lqr_Q", "lqr_R", "dlqr_Q", "dlqr_R"))
    assert not any(q.live for q in LQR_PID_PARAMETERS if q.name not in ("lqr_Q", "lqr_R", "dlqr_Q", "dlqr_R"))


def test_a_run_defaults_to_the_published_gains_in_policy_mode_without_integral_or_limit():
    p = by_name(LQR_PID_PARAMETERS)
    assert (p["gains"].default, p["command"].default, p["integral"].default) == ("published", "policy", False)
    assert p["current_limit"].default == math.inf and p["current_limit"].allow_inf
    assert p["Ts"].default == 1e-3 and p["Ts"].unit == "s"
    assert by_name(FEEDFORWARD_PARAMETERS)["feedforward"].choices == ("published", "physical")


def test_the_reference_holds_section_3_1s_point():
    p = by_name(REFERENCE_PARAMETERS)
    assert np.array_equal(p["set_point"].default, [math.pi / 3, math.pi / 2]) and p["set_point"].live
    assert p["reference"].choices == ("point", "rotating") and p["Ts"].default == 1e-3
