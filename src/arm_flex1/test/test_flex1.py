"""flex1 without middleware: the model's physics, the LQR design, the nodes of a run and the twin."""
import math

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_common.parameters import ParameterError, validate
from arm_analysis.step_metrics import step_metrics
from arm_flex1.controller import FLEX1_CONTROLLER_PARAMETERS, controller_from_config, design
from arm_flex1.model import Flex1Params, derivative, energy, equilibrium, linearise
from arm_flex1.plant import Flex1Plant
from arm_flex1.system import SYSTEM, flex1_nodes

PARAMS = Flex1Params()


def run_open_loop(plant, x, current, steps):
    law = MotorLaw(current=np.array([current]))
    xs = [x]
    for _ in range(steps):
        x = plant.step(x, law)
        xs.append(x)
    return np.array(xs)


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


def test_the_twin_settles_on_the_set_point():
    run = SYSTEM.simulate({"setpoint": 1.0, "duration": 3.0})
    x_star = run.extra["x_star"]
    m = step_metrics(run.t, run.x[:, 0], target=1.0)
    assert run.diverged_at is None and len(run.t) == 3001
    assert m.settling_time < 1.0 and m.overshoot_pct < 2.0
    assert np.max(np.abs(run.x[-1] - x_star)) < 1e-9
    assert run.current[-1, 0] == pytest.approx(PARAMS.MgL * math.sin(1.0) / PARAMS.k_t, abs=1e-9)


def test_the_stack_fixes_zoh_and_names_a_bad_setting():
    nodes = {n.name: n for n in flex1_nodes({"setpoint": 0.5, "Ts": 0.002, "k": 80.0})}
    assert list(nodes) == ["flex1_controller", "current_driver", "sim"]
    assert nodes["sim"].params["command"] == nodes["current_driver"].params["command"] == "zoh"
    assert nodes["current_driver"].params["use_feedforward"] is False
    assert nodes["sim"].params["k"] == nodes["flex1_controller"].params["k"] == 80.0   # one model for both
    assert nodes["current_driver"].params["Ts"] == nodes["sim"].params["Ts"] == 0.002
    robust = {n.name: n.params for n in flex1_nodes({"plant.k": 80.0})}
    assert robust["sim"]["k"] == 80.0 and "k" not in robust["flex1_controller"]   # the controller keeps 100
    for bad in ({"command": "policy"}, {"setponit": 1.0}, {"plant.setpoint": 1.0}):
        with pytest.raises(ParameterError):
            flex1_nodes(bad)
    with pytest.raises(ParameterError, match="'setpoint'"):
        SYSTEM.resolve({"setpoint": 9.0})
    with pytest.raises(ParameterError, match="'Q'.*stabilising"):   # refused before any process starts
        flex1_nodes({"Q": [0.0, 0.0, 0.0, 0.0], "b": 0.0})


def test_the_weights_sweep_runs_one_step_per_r_and_tabulates_them():
    from arm_flex1.study import R_VALUES, SWEEP
    runs = SWEEP.runs({"duration": 1.0})
    assert [r.overrides["R"] for r in runs] == list(R_VALUES) and {r.scenario for r in runs} == {"flex1-step"}
    with pytest.raises(ValueError, match="do not --set R"):
        SWEEP.runs({"R": 2.0})
    step = {"overshoot_pct": 0.0, "rise_s": 0.2, "settling_s": None, "peak_current_a": 10.0, "rms_current_a": 1.0}
    text = SWEEP.summarize({"R=10": {"step": step, "design": {"R": 10.0}}, "R=1": {"step": step, "design": {"R": 1.0}}},
                           {"R=0.1": "exit 4: stack: the sim stopped"}, None)
    assert text.index("| 1.0 |") < text.index("| 10.0 |") and "not reached" in text and "R=0.1: exit 4" in text
