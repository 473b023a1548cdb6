"""flex1 as the framework runs it (arm_flex1.system): the nodes of a run from its settings, and its twin."""
import math

import numpy as np
import pytest

from arm_analysis.step_metrics import step_metrics
from arm_common.parameters import ParameterError
from arm_flex1.model import Flex1Params
from arm_flex1.system import SYSTEM, flex1_nodes

PARAMS = Flex1Params()


def test_the_nodes_are_the_controller_the_driver_and_the_sim_last_waiting_for_the_others():
    nodes = flex1_nodes({})
    assert [(n.package, n.executable, n.name) for n in nodes] == [
        ("arm_flex1", "flex1_controller", "flex1_controller"), ("arm_motor_drive", "current_driver", "current_driver"),
        ("arm_sim", "sim", "sim")]
    sim = nodes[2].params
    assert sim["wait_for_nodes"] == "flex1_controller,current_driver,recorder"
    assert sim == {"system": "flex1", "command": "zoh", "wait_for_nodes": "flex1_controller,current_driver,recorder"}
    assert nodes[1].params == {"command": "zoh", "joints": "link,motor", "motors": "motor", "use_feedforward": False}
    assert nodes[0].params == {}                       # the controller runs on its defaults
    assert all(n.schema for n in nodes)


def test_the_stack_sets_what_it_derives_and_refuses_a_user_setting_it():
    from arm_flex1.system import FIXED, PLANT_PREFIX
    assert FIXED == {"system": "flex1", "command": "zoh", "use_feedforward": False, "joints": "link,motor",
                     "motors": "motor"} and PLANT_PREFIX == "plant."
    for derived in ("wait_for_nodes", "joints", "use_feedforward", "system"):
        with pytest.raises(ParameterError, match=rf"^parameter '{derived}' "):
            flex1_nodes({derived: "x"})
    with pytest.raises(ParameterError, match=r"^parameter 'mode' = 'electrical' is invalid: allowed 'ideal' for flex1"):
        flex1_nodes({"mode": "electrical"})
    with pytest.raises(ParameterError, match=r"^parameter 'Q' = \[0\.0, 0\.0, 0\.0, 0\.0\] is invalid: allowed weights "
                                             r"with a stabilising LQR \(no stabilising LQR for Q"):
        flex1_nodes({"Q": [0.0, 0.0, 0.0, 0.0], "b": 0.0})
    with pytest.raises(ParameterError, match=r"^parameter 'R' = -1\.0 "):   # the schema's own refusal, as it is
        flex1_nodes({"R": -1.0})


def test_the_system_registers_its_parts_by_import_path():
    assert SYSTEM.name == "flex1" and SYSTEM.joint_names == ("link", "motor")
    assert (SYSTEM.plant, SYSTEM.sim_parameters, SYSTEM.nodes, SYSTEM.twin, SYSTEM.report, SYSTEM.geometry) == (
        "arm_flex1.plant:plant_from_config", "arm_flex1.plant:FLEX1_SIM_PARAMETERS", "arm_flex1.system:flex1_nodes",
        "arm_flex1.system:flex1_twin", "arm_flex1.report", "arm_flex1.geometry:geometry")
    assert SYSTEM.scenarios == "arm_flex1" and SYSTEM.sweeps == {"flex1-weights": "arm_flex1.study:SWEEP"}
    c = SYSTEM.conformance
    assert (c.scenario, c.settings, c.realtime_settings) == ("flex1-step", {"duration": 0.2}, {"Ts": 0.005})
    assert all(SYSTEM.load(field) is not None for field in ("plant", "nodes", "twin", "geometry"))
    assert "LQR" in SYSTEM.description and "4 states" in SYSTEM.description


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


def test_the_twin_settles_on_the_set_point():
    run = SYSTEM.simulate({"setpoint": 1.0, "duration": 3.0})
    x_star = run.extra["x_star"]
    m = step_metrics(run.t, run.x[:, 0], target=1.0)
    assert run.diverged_at is None and len(run.t) == 3001
    assert m.settling_time < 1.0 and m.overshoot_pct < 2.0
    assert np.max(np.abs(run.x[-1] - x_star)) < 1e-9
    assert run.current[-1, 0] == pytest.approx(PARAMS.MgL * math.sin(1.0) / PARAMS.k_t, abs=1e-9)


def test_the_twin_is_the_nodes_loop_step_by_step():
    """Each step's current is the controller's law on the measured state, through the driver, held by the plant."""
    from arm_common.parameters import validate
    from arm_flex1.controller import controller_from_config
    nodes = SYSTEM.resolve({"setpoint": 0.6, "duration": 0.05, "Ts": 0.002})
    run = SYSTEM.load("twin")(nodes)
    law, _ = controller_from_config(validate(nodes[0].schema, nodes[0].params))
    assert len(run.t) == 26 and np.allclose(run.t, np.arange(26) * 0.002)
    for k in range(25):
        assert run.current[k, 0] == law.current(run.x[k])
    assert np.array_equal(run.extra["x_star"], law.x_star)
