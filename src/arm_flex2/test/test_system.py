"""flex2 as the framework runs it (arm_flex2.system): the nodes of a run from its settings, and its twin, the same
loop without middleware. The twin reproduces Table 3 for pd_ff without ROS (all three controllers run through the
real stack in tests/integration/test_flex2_stack.py, with the same tolerances; pid_ff's published e5/e7 break the
links' static balance, see test_published_tables and docs/flex2-model.md)."""
import numpy as np
import pytest

from arm_common import system
from arm_common.parameters import ParameterError
from arm_common.scenarios import load
from arm_common.system import simulate
from arm_flex2.analysis import ERROR_SIGN, windowed_extremes
from arm_flex2.system import CONTROLLERS, SYSTEM, flex2_drive_settings, flex2_nodes, plant_only


def point(**overrides):
    """flex2-point's settings as `flex2_nodes` gets them (System.resolve takes the launch settings out)."""
    settings = load("flex2-point").with_overrides(overrides).settings
    settings.pop("compose")
    return settings


def nodes_of(settings):
    return {n.name: n for n in flex2_nodes(dict(settings))}


@pytest.mark.parametrize("controller, names", [
    ("pd", ["reference", "lqr_pid", "current_driver", "sim"]),
    ("pd_ff", ["reference", "lqr_pid", "feedforward", "current_driver", "sim"]),
    ("pid_ff", ["reference", "lqr_pid", "feedforward", "current_driver", "sim"])])
def test_the_controller_chooses_the_nodes_and_the_sim_comes_last(controller, names):
    nodes = nodes_of(point(controller=controller))
    assert list(nodes) == names
    assert nodes["sim"].params["wait_for_nodes"] == ",".join(names[:-1] + ["recorder"])
    assert nodes["lqr_pid"].params["integral"] is (controller == "pid_ff")
    assert nodes["current_driver"].params["use_feedforward"] is (controller != "pd")
    assert [(n.package, n.executable) for n in nodes.values()] == [
        {"reference": ("arm_control", "reference"), "lqr_pid": ("arm_control", "lqr_pid"),
         "feedforward": ("arm_control", "feedforward"), "current_driver": ("arm_motor_drive", "current_driver"),
         "sim": ("arm_sim", "sim")}[name] for name in names]
    assert CONTROLLERS == ("pd", "pd_ff", "pid_ff")


def test_every_node_gets_the_settings_its_schema_declares_and_the_system():
    nodes = nodes_of(point(controller="pd_ff", k_s=480.0, Ts=2e-3, set_point=[0.1, 0.2]))
    for name in ("reference", "lqr_pid", "feedforward"):
        assert nodes[name].params["system"] == "flex2"
    for name in ("lqr_pid", "feedforward", "sim"):
        assert nodes[name].params["k_s"] == 480.0                      # one model for all
    assert "k_s" not in nodes["reference"].params and "set_point" not in nodes["lqr_pid"].params
    assert nodes["reference"].params["set_point"] == [0.1, 0.2]
    assert {nodes[n].params["Ts"] for n in nodes if n != "feedforward"} == {2e-3}
    assert "Ts" not in nodes["feedforward"].params                     # it has no period
    assert "controller" not in nodes["lqr_pid"].params and "compose" not in nodes["sim"].params
    assert all(n.schema is not None for n in nodes.values())


def test_a_plant_setting_reaches_the_sim_alone():
    nodes = nodes_of(point(**{"k_s": 480.0, "plant.k_s": 430.0, "plant.variant": "physical"}))
    assert nodes["sim"].params["k_s"] == 430.0 and nodes["sim"].params["variant"] == "physical"
    assert nodes["lqr_pid"].params["k_s"] == nodes["feedforward"].params["k_s"] == 480.0
    assert nodes["lqr_pid"].params["variant"] == "published"
    assert plant_only({"plant.k_s": 1.0, "k_s": 2.0, "Ts": 1e-3}) == {"k_s": 1.0}


def test_a_plant_setting_that_is_no_model_parameter_is_refused():
    with pytest.raises(ParameterError, match=r"parameter 'plant.Ts' = 0.01 is invalid: allowed plant.<a model "
                                             r"parameter>: J, L1, L2, b_s, b_v, g, k_a, k_s, k_t, m1, m2, variant$"):
        system.resolve("flex2", {**point(), "plant.Ts": 0.01})


def test_the_drives_back_emf_constant_is_the_plants_k_t_unless_given():
    assert flex2_drive_settings({})["k_b"] == 0.8 and flex2_drive_settings({"k_t": 0.6})["k_b"] == 0.6
    assert flex2_drive_settings({"k_t": 0.6, "k_b": 0.5})["k_b"] == 0.5
    assert nodes_of(point(k_t=0.7))["current_driver"].params["k_b"] == 0.7


def test_an_electrical_drive_needs_zoh():
    assert nodes_of(point(mode="electrical", command="zoh"))["current_driver"].params["mode"] == "electrical"
    with pytest.raises(ParameterError, match=r"^parameter 'mode' = 'switching' is invalid: allowed 'ideal' with "
                                             r"command=policy \(the electrical drive is a sampled current loop: use "
                                             r"command=zoh\)$"):
        flex2_nodes(point(mode="switching"))


def test_a_users_feedback_node_takes_lqr_pids_place():
    nodes = nodes_of(point(controller_node="my_pkg/my_ctrl"))
    assert (nodes["lqr_pid"].package, nodes["lqr_pid"].executable) == ("my_pkg", "my_ctrl")
    assert "controller_node" not in nodes["lqr_pid"].params
    assert "system" not in nodes["lqr_pid"].params and nodes_of(point())["lqr_pid"].params["system"] == "flex2"
    for bad in ("my_pkg", "/my_ctrl", "my_pkg/"):
        with pytest.raises(ParameterError, match=rf"^parameter 'controller_node' = '{bad}' is invalid: allowed "
                                                 r"PACKAGE/EXECUTABLE$"):
            flex2_nodes(point(controller_node=bad))
    with pytest.raises(ValueError, match=r"^no twin for the user controller my_pkg/my_ctrl: the twin runs lqr_pid's "
                                         r"law$"):
        SYSTEM.load("twin")(flex2_nodes(point(controller_node="my_pkg/my_ctrl")))


def test_an_unknown_controller_or_setting_is_refused_naming_what_is_allowed():
    with pytest.raises(ParameterError, match=r"^parameter 'controller' = 'pi' is invalid: allowed one of 'pd', "
                                             r"'pd_ff', 'pid_ff'$"):
        flex2_nodes(point(controller="pi"))
    with pytest.raises(ParameterError, match=r"^parameter 'gain' = 'lqr' is invalid: allowed a setting of the flex2 "
                                             r"stack: .*, or plant\.<model parameter>$"):
        flex2_nodes(point(gain="lqr"))
    for derived in ("integral", "use_feedforward", "wait_for_nodes", "system"):
        with pytest.raises(ParameterError, match=rf"'{derived}'"):
            flex2_nodes(point(**{derived: True}))


def test_the_system_registers_its_parts_by_import_path():
    assert SYSTEM.name == "flex2" and SYSTEM.joint_names == ("link1", "link2", "motor1", "motor2")
    assert (SYSTEM.plant, SYSTEM.sim_parameters) == ("arm_flex2.plant:plant_from_config",
                                                    "arm_flex2.plant:FLEX2_SIM_PARAMETERS")
    assert (SYSTEM.nodes, SYSTEM.twin) == ("arm_flex2.system:flex2_nodes", "arm_flex2.system:flex2_twin")
    assert (SYSTEM.report, SYSTEM.geometry, SYSTEM.control, SYSTEM.scenarios) == (
        "arm_flex2.report", "arm_flex2.geometry:geometry", "arm_flex2.control:CONTROL", "arm_flex2")
    assert SYSTEM.sweeps == {"flex2-thesis": "arm_flex2.studies.thesis:SWEEP",
                             "flex2-drive": "arm_flex2.studies.drive:SWEEP",
                             "flex2-robustness": "arm_flex2.studies.robustness:SWEEP"}
    assert all(SYSTEM.load(field) is not None for field in ("plant", "nodes", "twin", "geometry", "control"))
    c = SYSTEM.conformance
    assert (c.scenario, c.realtime_settings) == ("flex2-point", {"Ts": 0.005})
    assert c.settings == {"duration": 0.2, "command": "zoh", "gains": "dlqr", "variant": "physical",
                          "feedforward": "physical"}
    assert "8 states" in SYSTEM.description


def test_the_twin_runs_the_nodes_laws_step_by_step():
    """The twin's law at each step is the one the nodes compute: the reference of the step's stamp, lqr_pid's
    current on (x, x̃), the feedforward added by the driver; checked here on zoh, where the law is one current."""
    from arm_common.parameters import validate
    from arm_flex2.control import law_from_config
    from arm_flex2.feedforward import feedforward_current
    from arm_flex2.model import Flex2Params
    from arm_flex2.references import reference
    settings = point(controller="pd_ff", command="zoh", gains="dlqr", variant="physical", feedforward="physical",
                     duration=0.01, set_point=[1.0, 1.2])
    run = simulate("flex2", settings)
    nodes = {n.name: validate(n.schema, n.params) for n in SYSTEM.resolve(settings)}
    law, _ = law_from_config(nodes["lqr_pid"])
    params = Flex2Params.from_config(nodes["feedforward"])
    for k in range(len(run.t) - 1):
        x_ref, _ = reference("point", run.t[k], [1.0, 1.2])
        assert np.array_equal(run.extra["x_ref"][k], x_ref)
        expected = law.current(run.x[k], x_ref) + feedforward_current(params, "physical", x_ref)
        assert np.allclose(run.current[k], expected, rtol=1e-12, atol=1e-9)
    assert len(run.extra["x_ref"]) == len(run.t) == 11


def test_the_twin_runs_the_drawn_plant_against_the_nominal_controller():
    short = {**point(), "duration": 0.05, "controller": "pd"}
    # The published K reads no model: a plant-only k_s is then the same run as a shared one.
    assert np.array_equal(system.simulate("flex2", {**short, "plant.k_s": 300.0}).x,
                          system.simulate("flex2", {**short, "k_s": 300.0}).x)
    # An LQR designed on the model: with plant.k_s the design stays nominal, with k_s it follows.
    lqr = {**short, "gains": "lqr"}
    plant_only_run = system.simulate("flex2", {**lqr, "plant.k_s": 300.0}).x
    assert not np.array_equal(plant_only_run, system.simulate("flex2", {**lqr, "k_s": 300.0}).x)
    assert not np.array_equal(plant_only_run, system.simulate("flex2", lqr).x)


def test_zoh_at_5e4_diverges_within_two_seconds():
    """The README's zoh claim on the twin: 5e-4 s diverges with Table 3's gains. (That 1e-4 s gives the policy
    mode's Table 3 is tests/integration/test_flex2_stack.py, against the stack's 20 s policy run.)"""
    run = simulate("flex2", point(controller="pd", command="zoh", Ts=5e-4, substeps=1, duration=2.0))
    assert run.diverged_at is not None and run.diverged_at < 2.0


# Table 3's pd_ff column as printed, and the largest relative difference allowed, each just above what the twin
# achieves (0.090, 0.034, 0.101, 3.34 %; the stack's run is the twin's bit for bit).
PAPER_PD_FF = {"e1": 0.0202, "e3": 0.005422, "e5": -0.01861, "e7": -0.002804}
TOLERANCE = {"e1": 1.2e-3, "e3": 6e-4, "e5": 1.3e-3, "e7": 3.5e-2}


def test_pd_ff_reproduces_table3_position_errors():
    run = simulate("flex2", point(controller="pd_ff"))
    errors = windowed_extremes(run.t, ERROR_SIGN * (run.x - run.extra["x_ref"]), (15.0, 20.0))
    for name, paper in PAPER_PD_FF.items():
        assert abs(errors[name]["signed"] - paper) <= TOLERANCE[name] * abs(paper), (name, errors[name], paper)


@pytest.mark.parametrize("name, value", [("motor_R_a", [1.0, 2.0, 3.0]), ("motor_current_limit", [5.0]),
                                         ("reductions", [1.0, 2.0, 3.0]), ("motor_joints", "theta1")])
def test_a_per_motor_setting_of_another_count_is_refused_before_the_run_in_any_mode(name, value):
    from arm_common.parameters import ParameterError
    from arm_flex2.system import SYSTEM
    with pytest.raises(ParameterError, match=rf"^parameter '{name}' = .* is invalid: allowed 2 (values|joints), "
                                             r"one per motor \(motor1, motor2\), or "):
        SYSTEM.resolve({"controller": "pd_ff", name: value})
    empty = "" if name == "motor_joints" else []         # every motor the scalar's value: accepted
    SYSTEM.resolve({"controller": "pd_ff", name: empty})
