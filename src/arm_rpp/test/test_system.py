"""arm_rpp.system: scenario settings → the nodes of an rpp run (reference, controller, generic driver, sim)."""
import math

import numpy as np
import pytest

from arm_analysis.step_metrics import step_metrics
from arm_common import scenarios, system
from arm_common.parameters import ParameterError
from arm_rpp.experiment import simulate_step
from arm_common.system import LAUNCH_SETTINGS, Conformance, load_path
from arm_rpp import report as rpp_report
from arm_rpp.control_parameters import RPP_CONTROLLER_PARAMETERS, RPP_REFERENCE_PARAMETERS
from arm_rpp.geometry import geometry
from arm_rpp.model import JOINT_NAMES
from arm_rpp.plant import RPP_SIM_PARAMETERS, plant_from_config
from arm_rpp.study import SWEEP
from arm_rpp.system import DEFAULT_CONTROLLER, FIXED, SYSTEM, rpp_nodes, rpp_twin


def settings(**overrides):
    return scenarios.load("rpp-step").with_overrides(overrides).settings


def node_settings(**overrides):
    """The scenario's settings as the system's `nodes` gets them: the launch settings (compose) removed."""
    return {k: v for k, v in settings(**overrides).items() if k not in LAUNCH_SETTINGS}


def test_rpp_nodes_wire_the_generic_driver_in_zoh():
    nodes = {n.name: n for n in system.resolve("rpp", settings(controller="lqr"))}
    assert list(nodes) == ["rpp_reference", "rpp_controller", "current_driver", "sim"]
    sim, driver = nodes["sim"].params, nodes["current_driver"].params
    assert sim["system"] == "rpp" and sim["command"] == "zoh" and driver["command"] == "zoh"
    assert sim["model"] == nodes["rpp_controller"].params["model"] == "printed_state_space"
    assert driver["motors"] == "motor1,motor2,motor3" and driver["use_feedforward"] is False
    assert sim["wait_for_nodes"] == "rpp_reference,rpp_controller,current_driver,recorder"
    assert nodes["rpp_reference"].params == {"step": 10.0, "Ts": 0.001}
    pid = {n.name: n for n in system.resolve("rpp", settings(controller="pid_interactive"))}
    assert pid["sim"].params["model"] == "transfer_function"


def test_rpp_nodes_reject_bad_settings():
    with pytest.raises(ParameterError, match="'model'"):
        system.resolve("rpp", settings(controller="lqr", model="transfer_function"))
    with pytest.raises(ParameterError, match="'controller'"):
        system.resolve("rpp", settings(controller="pid"))
    with pytest.raises(ParameterError, match="'gains'"):  # flex2's, not a parameter of any rpp node
        system.resolve("rpp", settings(gains="lqr"))
    assert {n.name: n for n in system.resolve("rpp", settings(watchdog_s=5.0))}["current_driver"].params[
        "watchdog_s"] == 5.0
    with pytest.raises(ParameterError, match="'derivative_filter_n'"):
        system.resolve("rpp", settings(derivative_filter_n=0.0))


def test_the_system_record_names_its_parts():
    assert (SYSTEM.name, SYSTEM.joint_names) == ("rpp", ("joint1", "joint2", "joint3"))
    assert SYSTEM.description == "cylindrical RPP arm: PID (parallel and interactive forms) against per-joint LQR"
    assert SYSTEM.load("plant") is plant_from_config and SYSTEM.load("sim_parameters") is RPP_SIM_PARAMETERS
    assert SYSTEM.load("nodes") is rpp_nodes and SYSTEM.load("twin") is rpp_twin
    assert SYSTEM.load("report") is rpp_report and SYSTEM.load("geometry") is geometry
    assert SYSTEM.scenarios == "arm_rpp" and load_path(SYSTEM.sweeps["rpp-compare"]) is SWEEP
    assert SYSTEM.conformance == Conformance("rpp-step", {"duration": 0.2}, {"Ts": 0.005})


def test_the_stack_fixes_the_drive_and_the_sim():
    assert FIXED == {"system": "rpp", "command": "zoh", "use_feedforward": False, "joints": "joint1,joint2,joint3",
                     "motors": "motor1,motor2,motor3"}
    assert DEFAULT_CONTROLLER == "pid_parallel"
    for name, value in FIXED.items():
        with pytest.raises(ParameterError, match=f"'{name}'"):
            rpp_nodes({**node_settings(), name: value})


def test_each_node_is_started_from_its_package():
    nodes = rpp_nodes(node_settings())
    assert [(n.package, n.executable, n.name) for n in nodes] == [
        ("arm_rpp", "rpp_reference", "rpp_reference"), ("arm_rpp", "rpp_controller", "rpp_controller"),
        ("arm_motor_drive", "current_driver", "current_driver"), ("arm_sim", "sim", "sim")]
    assert nodes[0].schema == RPP_REFERENCE_PARAMETERS and nodes[1].schema == RPP_CONTROLLER_PARAMETERS


@pytest.mark.parametrize("controller, model", [("lqr", "printed_state_space"), ("pid_textbook_series",
                                                                                "transfer_function")])
def test_the_design_model_is_each_controllers_own(controller, model):
    p = {n.name: n.params for n in rpp_nodes({**node_settings(), "controller": controller, "model": "design"})}
    assert p["rpp_controller"]["model"] == p["sim"]["model"] == model
    no_model = {k: v for k, v in node_settings().items() if k != "model"}
    p = {n.name: n.params for n in rpp_nodes({**no_model, "controller": controller})}
    assert p["sim"]["model"] == model
    p = {n.name: n.params for n in rpp_nodes({k: v for k, v in no_model.items() if k != "controller"})}
    assert p["sim"]["model"] == "transfer_function"          # the default controller's


def test_a_pid_may_run_on_the_printed_models():
    p = {n.name: n.params for n in rpp_nodes({**node_settings(), "controller": "pid_parallel",
                                               "model": "printed_state_space"})}
    assert p["sim"]["model"] == "printed_state_space"


def run_positions(controller):
    return (0, 2, 4) if controller != "lqr" else (0, 4, 6)


def test_the_twin_is_each_joints_step_experiment_bit_for_bit():
    for controller, options in (("lqr", {}), ("pid_interactive", {"k_t": [0.5, 2.0, 4.0]})):
        run = rpp_twin(system.resolve("rpp", settings(controller=controller, duration=0.05, **options)))
        assert len(run.t) == 51
        for j, joint in enumerate(JOINT_NAMES):
            _, y, u = simulate_step(joint, controller, 0.05, 1e-3)
            np.testing.assert_array_equal(run.x[:, run_positions(controller)[j]], y)
            k_t = options.get("k_t", [1.0] * 3)[j]
            np.testing.assert_array_equal(run.current[:, j] * k_t, u[:-1])


def test_default_duration_holds_every_finite_settling_time():
    """15 s: every joint × controller settles (2 %) within the run but LQR joint 1 (its pole is −3.5e-5 1/s)."""
    duration, ts = settings()["duration"], settings()["Ts"]
    for joint in JOINT_NAMES:
        for controller in ("pid_parallel", "pid_interactive", "lqr"):
            t, y, u = simulate_step(joint, controller, duration, ts)
            settled = step_metrics(t, y, target=10.0).settling_time
            if (joint, controller) == ("joint1", "lqr"):
                assert math.isnan(settled)
            else:
                assert settled < duration - 5.0
