"""arm_rrr.system: settings → the nodes of an rrr run carrying the planner's inputs, and the numpy twin of the
closed loop."""
import math

import numpy as np
import pytest

from arm_common import system
from arm_common.parameters import ParameterError
from arm_rrr.model import RrrParams, inverse_dynamics
from arm_rrr.planning.case_runner import run_case
from arm_rrr.planning.planner import plan
from arm_rrr.planning.torque_metrics import torque_metrics
from arm_common.system import Conformance, load_path
from arm_rrr import report as rrr_report
from arm_rrr.control_parameters import RRR_CONTROLLER_PARAMETERS, RRR_REFERENCE_PARAMETERS
from arm_rrr.geometry import geometry
from arm_rrr.plant import RRR_SIM_PARAMETERS, plant_from_config
from arm_rrr.study import SWEEP
from arm_rrr.system import STACK_SET, SYSTEM, rrr_nodes, rrr_twin

PUBLISHED = RrrParams(mass_matrix="published")


def by_name(nodes):
    return {n.name: n.params for n in nodes}


def test_case_5_passes_its_vertex_orientations(settings):
    p = by_name(system.resolve("rrr", settings(case="5b")))["rrr_reference"]
    assert p["method"] == "nonredundant" and p["k"] == 0.0       # no gravity weight: the schema's 0
    assert np.allclose(np.degrees([p["alpha_1a"], *p["later_alphas"]]), [15.0, 60.0, 45.0, 22.5, 18.0])


def test_unknown_or_derived_settings_are_refused(settings):
    with pytest.raises(ParameterError, match="'Kp'"):
        rrr_nodes({**settings(), "Kp": 3.0})
    with pytest.raises(ParameterError, match="'q0'"):  # the stack sets the start from the case
        rrr_nodes({**settings(), "q0": [0.0, 0.0, 0.0]})


def test_the_system_record_names_its_parts():
    assert (SYSTEM.name, SYSTEM.joint_names) == ("rrr", ("joint1", "joint2", "joint3"))
    assert SYSTEM.description.startswith("3-DOF planar redundant arm on a square path")
    assert SYSTEM.load("plant") is plant_from_config and SYSTEM.load("sim_parameters") is RRR_SIM_PARAMETERS
    assert SYSTEM.load("nodes") is rrr_nodes and SYSTEM.load("twin") is rrr_twin
    assert SYSTEM.load("report") is rrr_report and SYSTEM.load("geometry") is geometry
    assert SYSTEM.scenarios == "arm_rrr" and list(SYSTEM.sweeps) == ["rrr-table4"]
    assert load_path(SYSTEM.sweeps["rrr-table4"]) is SWEEP
    assert SYSTEM.conformance == Conformance("rrr-square", {"case": "1a", "duration": 0.2}, {"Ts": 0.005})


def test_each_node_is_started_from_its_package(settings):
    nodes = rrr_nodes(settings(case="1a", duration=0.01))
    assert [(n.package, n.executable, n.name) for n in nodes] == [
        ("arm_rrr", "rrr_reference", "rrr_reference"), ("arm_rrr", "rrr_controller", "rrr_controller"),
        ("arm_motor_drive", "current_driver", "current_driver"), ("arm_sim", "sim", "sim")]
    assert [n.schema for n in nodes][:2] == [RRR_REFERENCE_PARAMETERS, RRR_CONTROLLER_PARAMETERS]


@pytest.mark.parametrize("name", sorted(STACK_SET - {"k"}))      # k is a setting of the stack too: the case's k
def test_what_the_stack_derives_cannot_be_set(settings, name):
    with pytest.raises(ParameterError, match=f"'{name}'"):
        rrr_nodes({**settings(duration=0.01), name: 0.0})


def test_the_stack_derives_the_nodes_inputs_from_the_case():
    assert STACK_SET == {"method", "k", "alpha_1a", "later_alphas", "joints", "motors", "command", "use_feedforward",
                         "system", "q0", "wait_for_nodes"}


def test_the_drive_gets_the_planned_grid_and_the_motors(settings):
    p = by_name(rrr_nodes(settings(case="1a", Ts=0.002, duration=0.01)))
    assert (p["current_driver"]["joints"], p["current_driver"]["motors"]) == ("joint1,joint2,joint3",
                                                                             "motor1,motor2,motor3")
    assert p["current_driver"]["Ts"] == p["sim"]["Ts"] == p["rrr_reference"]["Ts"] == 0.002
    assert p["sim"]["duration"] == pytest.approx(0.012)        # one step more than the plan
    assert p["rrr_reference"]["duration"] == 0.01
    assert "later_alphas" not in p["rrr_reference"]         # a local case: the schema's default stands


def test_the_plan_is_said_before_the_run(settings, capsys):
    rrr_nodes(settings(case="1a", duration=0.01))
    line = capsys.readouterr().err.strip().splitlines()[-1]
    assert line.startswith("rrr 1a: local_weighted, k = 0.000000, alpha_1A = 0.0000 deg; planned E = ")
    assert line.endswith(" N m (textbook mass matrix)") and "(optimised)" not in line
    rrr_nodes(settings(case="5c", mass_matrix="published", duration=0.01))
    line = capsys.readouterr().err.strip().splitlines()[-1]
    assert line.startswith("rrr 5c: nonredundant, alpha(vertices 1,2,3,4,1) = (30.000, 60.000, 45.000, 22.500, "
                           "18.000) deg; planned E = ") and line.endswith("(published mass matrix)")


def test_user_overrides_of_k_and_alpha(settings):
    p = by_name(rrr_nodes(settings(case="2c", k=0.25, alpha_1a_deg=-10.0)))["rrr_reference"]
    assert p["k"] == 0.25 and p["alpha_1a"] == math.radians(-10.0) and p["method"] == "local_unweighted"


def test_node_parameters_reach_every_node_that_declares_them(settings):
    p = by_name(rrr_nodes({**settings(), "masses": [5.0, 2.0, 1.5], "friction": [0.1, 0.1, 0.1], "omega_n": 20.0,
                           "watchdog_s": 5.0}))
    assert p["rrr_reference"]["masses"] == p["rrr_controller"]["masses"] == p["sim"]["masses"] == [5.0, 2.0, 1.5]
    assert p["sim"]["friction"] == [0.1] * 3 and p["rrr_controller"]["omega_n"] == 20.0
    assert p["current_driver"]["watchdog_s"] == 5.0


def test_case_1a_nodes_carry_the_planners_inputs(settings):
    nodes = system.resolve("rrr", settings(case="1a", mass_matrix="published"))
    assert [n.name for n in nodes] == ["rrr_reference", "rrr_controller", "current_driver", "sim"]
    p = by_name(nodes)
    ref, sim, drv = p["rrr_reference"], p["sim"], p["current_driver"]
    assert (ref["method"], ref["k"], ref["alpha_1a"], ref["mass_matrix"]) == ("local_weighted", 0.0, 0.0, "published")
    assert drv["command"] == sim["command"] == "zoh" and drv["use_feedforward"] is False
    assert sim["system"] == "rrr" and sim["wait_for_nodes"] == "rrr_reference,rrr_controller,current_driver,recorder"
    assert round(sim["duration"] / sim["Ts"]) == 2001  # a step for every planned sample t_0 … t_2000
    offline = run_case("1a", PUBLISHED).trajectory
    again = plan(ref["method"], ref["k"], ref["alpha_1a"], ref["later_alphas"], PUBLISHED, dt=ref["Ts"],
                 duration=ref["duration"])
    assert np.array_equal(again.tau, offline.tau) and np.array_equal(again.q, offline.q)
    assert np.array_equal(sim["q0"], offline.q[0])
    assert again.E == pytest.approx(51.03, rel=5e-3)


def test_twin_tracks_the_reference_and_applies_the_inverse_dynamics(twin_1a):
    params, twin = twin_1a
    tr = twin.extra["trajectory"]
    assert len(twin.t) == 602 and len(twin.current) == 601
    assert np.max(np.abs(twin.x[:601, :3] - tr.q)) < 1e-3  # the O(dt) floor of the Euler-planned reference
    applied = params["sim"]["k_t"] * twin.current
    ideal = inverse_dynamics(tr.q, tr.qd, tr.qdd, RrrParams())
    assert np.max(np.abs(applied - ideal)) < 0.5  # the PD part stays small on the reference
    assert torque_metrics(applied)[0] == pytest.approx(tr.E, rel=2e-3)


def test_twin_recovers_from_an_initial_offset(settings):
    nodes = system.resolve("rrr", settings(case="1a", duration=0.5))
    start = [n for n in nodes if n.name == "sim"][0]
    start.params["q0"] = (np.array(start.params["q0"]) + 0.05).tolist()
    twin = rrr_twin(nodes)
    error = np.abs(twin.x[:501, :3] - twin.extra["trajectory"].q).max(axis=1)
    assert error[0] == pytest.approx(0.05) and error[-1] < 2e-3
