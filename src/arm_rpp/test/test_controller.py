"""arm_rpp.controller: the three joints' laws of the rpp_controller node, called in lockstep order with the driver
and the plant, equal the offline twin bit for bit; the motor constants, the effort limit, the model a controller
needs and the LQR's gain sets."""
import math

import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_common.parameters import ParameterError
from arm_motor_drive.driver import CurrentDriver, DriverConfig
from arm_rpp.controller import (CONTROLLERS, DESIGN_MODEL, PID_FORM_OF, LqrJoint, PidJoint, RppController,
                                check_model, controller_from_config, joint_controller)
from arm_rpp.experiment import simulate_step
from arm_rpp.lqr import PUBLISHED_GAINS, gain_set
from arm_rpp.model import JOINT_NAMES, RppParams
from arm_rpp.pid_forms import printed_series_gains
from arm_rpp.parameters import state_from_measurement
from arm_rpp.plant import RppSimPlant

TS = 1e-3


def run_stack_classes(controller, duration, model=None, k_t=(1.0, 1.0, 1.0), **options):
    """The objects of rpp_controller, current_driver and sim, called in the order of one lockstep step."""
    law = RppController(controller, model, k_t=k_t, **options)
    plant = RppSimPlant(RppParams(model=law.model), k_t, TS)
    driver = CurrentDriver(DriverConfig(n_motors=3))
    reference = np.full(3, 10.0)
    n = int(round(duration / TS))
    x, current = plant.initial_state(), np.zeros(3)
    ys, us = [], []
    for _ in range(n + 1):
        position, velocity, effort = plant.measure(x, current)  # /joint_states
        ys.append(position[:3])
        us.append(effort[:3])
        x_seen = state_from_measurement(plant.entries, plant.joint_names, position, velocity, law.plant.n_states)
        command = driver.compose(MotorLaw(current=law.currents(reference, x_seen, TS)), None, TS)
        current = command.current_at(x, 0.0)
        x = plant.step(x, command)
    # The torque of the step ending at t_k+1 was held from t_k (what rpp_report reads).
    return np.array(ys), np.array(us[1:])


def test_lqr_needs_the_printed_models():
    with pytest.raises(ParameterError, match="'model'"):
        check_model("lqr", "transfer_function")
    with pytest.raises(ParameterError, match="'controller'"):
        check_model("fuzzy", "transfer_function")
    check_model("pid_parallel", "printed_state_space")  # a PID reads the position only: allowed
    assert DESIGN_MODEL["lqr"] == "printed_state_space" and DESIGN_MODEL["pid_parallel"] == "transfer_function"


def test_lqr_gain_sets():
    # Designed from the reproducing weights, the node's k is the paper's (section 3.2, 4 decimals) to its rounding.
    designed = RppController("lqr", lqr_gains="reproducing_weights").design()["joints"]
    assert np.allclose(designed["joint3"]["k"], (-8.6145, -12.4583, -18.4413, -28.5162), rtol=0, atol=5e-5)
    assert designed["joint2"]["k"][0] == pytest.approx(-0.0141, abs=5e-5)
    assert designed["joint3"]["k"] != list(PUBLISHED_GAINS["joint3"])   # designed, not the constant
    printed = RppController("lqr", lqr_gains="printed_weights").design()["joints"]
    assert printed["joint1"]["k"][0] == pytest.approx(-0.1, rel=1e-6)  # −√(1/100): 10 × the published k₁




def test_the_controllers_and_the_models_they_were_designed_on():
    assert PID_FORM_OF == {"pid_parallel": "printed_parallel", "pid_interactive": "printed_series",
                           "pid_textbook_parallel": "textbook_parallel", "pid_textbook_series": "textbook_series"}
    assert CONTROLLERS == ("pid_parallel", "pid_interactive", "pid_textbook_parallel", "pid_textbook_series", "lqr")
    assert DESIGN_MODEL == {"pid_parallel": "transfer_function", "pid_interactive": "transfer_function",
                            "pid_textbook_parallel": "transfer_function", "pid_textbook_series": "transfer_function",
                            "lqr": "printed_state_space"}
    assert RppController("pid_textbook_series").model == "transfer_function"
    assert RppController("pid_parallel", "printed_state_space").model == "printed_state_space"


def test_check_model_names_what_is_allowed():
    with pytest.raises(ParameterError, match=r"^parameter 'controller' = 'fuzzy' is invalid: allowed one of "
                                             r"'pid_parallel', 'pid_interactive', 'pid_textbook_parallel', "
                                             r"'pid_textbook_series', 'lqr'$"):
        check_model("fuzzy", "transfer_function")
    with pytest.raises(ParameterError, match=r"^parameter 'model' = 'coupled' is invalid: allowed one of "
                                             r"'transfer_function', 'printed_state_space'$"):
        check_model("pid_parallel", "coupled")
    with pytest.raises(ParameterError, match=r"allowed 'printed_state_space' for controller 'lqr' \(its gains are for "
                                             r"the printed models' 4, 2 and 4 states\)$"):
        check_model("lqr", "transfer_function")


def test_a_pid_joint_is_its_form_with_table_2_and_its_options():
    joint = PidJoint("joint2", "pid_interactive", effort_limit=50.0, n=100.0, anti_windup="none")
    assert joint.form == "printed_series" and joint.table2 == (30.0, 6.0, 0.35)
    assert joint.pid.gains == printed_series_gains(30.0, 6.0, 0.35)
    assert (joint.pid.n, joint.pid.u_min, joint.pid.u_max, joint.pid.anti_windup) == (100.0, -50.0, 50.0, "none")
    assert joint.design() == {"form": "printed_series", "K": 30.0, "Ti": 6.0, "Td": 0.35,
                              "kp": 30.0 + 0.35 / 6.0, "ki": 1 / 6.0, "kd": 30.0 * 0.35, "derivative_filter_n": 100.0,
                              "filter_time_s": joint.pid.filter_time, "effort_limit": 50.0, "anti_windup": "none"}
    defaults = PidJoint("joint1", "pid_parallel").pid
    assert (defaults.n, defaults.u_max, defaults.anti_windup) == (1000.0, math.inf, "conditional")


def test_a_pid_joint_acts_on_the_position_error_alone():
    joint = PidJoint("joint3", "pid_textbook_parallel")
    reference = PidJoint("joint3", "pid_textbook_parallel")
    u = joint.command(10.0, np.array([2.0, 99.0]), TS)            # the velocity does not enter
    assert u == reference.pid.update(8.0, TS)


def test_an_lqr_joint_is_the_tracker_of_its_gain_set_clipped():
    joint = LqrJoint("joint3", gain_set="printed_weights", effort_limit=2.0)
    assert joint.gain_set == "printed_weights" and joint.published == PUBLISHED_GAINS["joint3"]
    np.testing.assert_array_equal(joint.tracker.k, gain_set("joint3", "printed_weights"))
    x = np.array([0.5, 0.0, 0.0, 0.0])
    unclipped = joint.tracker.command(0.0, x)
    assert abs(unclipped) > 2.0 and joint.command(0.0, x, TS) == math.copysign(2.0, unclipped)
    assert joint.command(0.0, np.zeros(4), TS) == 0.0
    design = joint.design()
    assert design["gain_set"] == "printed_weights" and design["effort_limit"] == 2.0
    assert design["k"] == joint.tracker.k.tolist() and design["published_k"] == list(PUBLISHED_GAINS["joint3"])
    poles = joint.tracker.closed_loop_poles()
    assert sorted(map(tuple, design["closed_loop_poles"])) == sorted((p.real, p.imag) for p in poles)
    assert LqrJoint("joint1").gain_set == "published" and LqrJoint("joint1").effort_limit == math.inf


def test_a_joint_controller_by_name():
    assert isinstance(joint_controller("joint1", "lqr"), LqrJoint)
    assert joint_controller("joint1", "lqr", lqr_gains="printed_weights", effort_limit=3.0).effort_limit == 3.0
    pid = joint_controller("joint2", "pid_textbook_series", effort_limit=4.0, n=50.0, anti_windup="back_calculation")
    assert isinstance(pid, PidJoint) and (pid.pid.u_max, pid.pid.n, pid.pid.anti_windup) == (4.0, 50.0,
                                                                                            "back_calculation")
    with pytest.raises(ValueError, match=r"^joint must be one of \('joint1', 'joint2', 'joint3'\), got 'joint0'$"):
        joint_controller("joint0", "lqr")
    with pytest.raises(ValueError, match=r"^controller must be one of \('pid_parallel', .*'lqr'\), got 'fuzzy'$"):
        joint_controller("joint1", "fuzzy")


def test_each_joint_sees_its_own_slice_of_the_state():
    law = RppController("lqr")
    x = np.zeros(law.plant.n_states)
    x[law.plant.joint_slice(2)] = [0.5, 0.0, 0.0, 0.0]
    u = law.torques(np.zeros(3), x, TS)
    assert u[0] == 0.0 and u[1] == 0.0 and u[2] == pytest.approx(-PUBLISHED_GAINS["joint3"][0] * 0.5)


@pytest.mark.parametrize("k_t", [(1.0, 1.0), (1.0, 0.0, 1.0), (1.0, -1.0, 1.0)])
def test_the_motor_constants_are_three_positive_numbers(k_t):
    with pytest.raises(ValueError, match=r"^k_t must be 3 positive numbers, got "):
        RppController("pid_parallel", k_t=k_t)


def test_the_controllers_design_record():
    law = RppController("pid_parallel", k_t=(0.5, 1.0, 2.0))
    design = law.design()
    assert (design["controller"], design["model"], design["k_t"]) == ("pid_parallel", "transfer_function",
                                                                       [0.5, 1.0, 2.0])
    assert list(design["joints"]) == ["joint1", "joint2", "joint3"]
    assert design["joints"]["joint2"] == law.joints[1].design()


def test_the_controller_of_a_node_configuration():
    config = {"controller": "pid_textbook_parallel", "model": "printed_state_space", "k_t": [1.0, 2.0, 3.0],
              "lqr_gains": "published", "effort_limit": 7.0, "derivative_filter_n": 20.0, "anti_windup": "none"}
    law = controller_from_config(config)
    assert (law.controller, law.model, law.k_t.tolist()) == ("pid_textbook_parallel", "printed_state_space",
                                                             [1.0, 2.0, 3.0])
    assert all((j.pid.u_max, j.pid.n, j.pid.anti_windup) == (7.0, 20.0, "none") for j in law.joints)
    lqr = controller_from_config({**config, "controller": "lqr", "lqr_gains": "printed_weights"})
    assert all(j.gain_set == "printed_weights" and j.effort_limit == 7.0 for j in lqr.joints)


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_stack_classes_equal_the_offline_twin_bit_for_bit(controller):
    y, u = run_stack_classes(controller, 0.4)
    for j, joint in enumerate(JOINT_NAMES):
        _, y_twin, u_twin = simulate_step(joint, controller, 0.4, TS)
        assert np.array_equal(y[:, j], y_twin)
        assert np.array_equal(u[:, j], u_twin[:-1])


def test_motor_constant_scales_current_not_torque():
    y1, u1 = run_stack_classes("pid_parallel", 0.2)
    y2, u2 = run_stack_classes("pid_parallel", 0.2, k_t=(0.5, 2.0, 4.0))
    assert np.allclose(y1, y2, rtol=1e-12, atol=1e-12) and np.allclose(u1, u2, rtol=1e-12)
    law = RppController("lqr", k_t=(0.5, 2.0, 4.0))
    x = np.zeros(law.plant.n_states)
    assert law.currents(np.full(3, 10.0), x, TS) == pytest.approx(law.torques(np.full(3, 10.0), x, TS)
                                                                     / np.array([0.5, 2.0, 4.0]))


def test_effort_limit_clips_every_controller():
    for controller in ("pid_parallel", "lqr"):
        _, u = run_stack_classes(controller, 0.2, effort_limit=0.05)
        assert np.max(np.abs(u)) == pytest.approx(0.05)
