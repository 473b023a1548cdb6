"""The run's description on /arm/run_description, without ROS."""
import json
import math

import numpy as np
import pytest

from arm_common import run_description as rd
from arm_common import scenarios, system


def test_run_info_rebuilds_what_the_launcher_knew_from_the_nodes_messages():
    scn = scenarios.load("flex2-point").with_overrides({"controller": "pd", "duration": 2.0})
    nodes = rd.describe_run(system.resolve(scn.system, scn.settings), scn)
    sim = next(n for n in nodes if n.name == "sim").params
    texts = [rd.message(n.name, n.params, ()) for n in nodes]
    texts.append(rd.message("current_driver", {}, ["current_limit"], changed_at_ns=1_500_000_000,
                            changed={"current_limit": 5.0}))
    info = rd.run_info(texts)
    assert info["system"] == "flex2" and info["scenario"] == "flex2-point"
    assert info["settings"] == json.loads(json.dumps(scn.settings))   # what `arm run`'s metadata holds
    assert info["window"] == [15.0, 20.0] and sim["window"] == [15.0, 20.0]
    assert info["nodes"]["lqr_pid"] == next(n for n in nodes if n.name == "lqr_pid").params
    assert info["parameter_changes"] == [{"t": 1.5, "node": "current_driver", "name": "current_limit", "value": 5.0}]


def test_a_sim_started_by_hand_describes_no_scenario_and_the_whole_run():
    info = rd.run_info([rd.message("sim", {"system": "flex2", "scenario": "", "run_settings": "{}",
                                           "window": [0.0, math.inf]}, ())])
    assert info == {"nodes": info["nodes"], "parameter_changes": [], "system": "flex2", "settings": {}}
    assert rd.run_info([]) == {}


def test_the_design_weights_parameters_are_the_designs_defaults():
    """Bit-identical designs: the weights the schema gives are the constants the designs used before."""
    from arm_flex2 import gains
    from arm_flex2.control_parameters import LQR_PID_PARAMETERS
    defaults = {p.name: p.default for p in LQR_PID_PARAMETERS}
    assert np.array_equal(np.diag(defaults["lqr_Q"]), gains.PUBLISHED_Q)
    assert np.array_equal(np.diag(defaults["lqr_R"]), gains.PUBLISHED_R)
    assert np.array_equal(np.diag(defaults["dlqr_Q"]), gains.DLQR_Q)
    assert np.array_equal(np.diag(defaults["dlqr_R"]), gains.DLQR_R)


def test_the_default_set_point_is_section_3_1s_and_another_is_held():
    from arm_flex2.control_parameters import REFERENCE_PARAMETERS
    from arm_flex2.references import POINT, reference
    (set_point,) = [p.default for p in REFERENCE_PARAMETERS if p.name == "set_point"]
    assert tuple(set_point) == POINT
    x, rate = reference("point", 3.0, [0.9, 1.2])
    assert x.tolist() == [0.9, 0.0, 1.2, 0.0, 0.9, 0.0, 1.2, 0.0] and not rate.any()


def test_a_nodes_message_is_its_name_parameters_and_live_ones_sorted():
    assert json.loads(rd.message("lqr_pid", {"k": 2.0}, ["kd", "k"])) == {
        "node": "lqr_pid", "parameters": {"k": 2.0}, "live": ["k", "kd"], "changed_at_ns": None, "changed": {}}
    assert json.loads(rd.message("lqr_pid", {}, (), changed_at_ns=5, changed={"k": 3.0}))["changed"] == {"k": 3.0}
    assert (rd.TOPIC, rd.TYPE, rd.DEPTH) == ("/arm/run_description", "std_msgs/msg/String", 100)


def test_the_sims_description_holds_the_scenario_its_settings_as_json_and_the_window():
    from pathlib import Path
    d = rd.sim_description("mine", {"b": 1, "a": Path("/x")}, (0, 2))
    assert d == {"scenario": "mine", "run_settings": '{"a": "/x", "b": 1}', "window": [0.0, 2.0]}
    assert all(isinstance(v, float) for v in d["window"])


def test_only_the_sim_carries_the_description():
    from arm_common.system import NodeSpec
    scn = scenarios.Scenario("s", "toy", "", {"Ts": 0.1}, (1.0, 2.0))
    nodes = [NodeSpec("p", "e", "ctl", {"k": 1}), NodeSpec("p", "e", "sim", {"Ts": 0.1})]
    ctl, sim = rd.describe_run(nodes, scn)
    assert ctl is nodes[0] and sim.params == {"Ts": 0.1, "scenario": "s", "run_settings": '{"Ts": 0.1}',
                                              "window": [1.0, 2.0]}


def test_the_first_start_message_of_a_node_counts_and_changes_come_in_time_order():
    texts = [rd.message("ctl", {"k": 1.0}, ["k"]), rd.message("ctl", {"k": 9.0}, ["k"]),
             rd.message("ctl", {}, ["k"], changed_at_ns=2_000_000_000, changed={"k": 3.0, "a": 1}),
             rd.message("drv", {"lim": 1.0}, ["lim"], changed_at_ns=500_000_000, changed={"lim": 2.0})]
    info = rd.run_info(texts)
    assert info["nodes"] == {"ctl": {"k": 1.0}} and "system" not in info
    assert info["parameter_changes"] == [{"t": 0.5, "node": "drv", "name": "lim", "value": 2.0},
                                         {"t": 2.0, "node": "ctl", "name": "a", "value": 1},
                                         {"t": 2.0, "node": "ctl", "name": "k", "value": 3.0}]


def test_a_sims_window_and_settings_as_given_or_the_whole_run():
    sim = {"system": "toy", "scenario": "", "run_settings": "", "window": [1, 2.5]}
    assert rd.run_info([rd.message("sim", sim, ())]) == {
        "nodes": {"sim": sim}, "parameter_changes": [], "system": "toy", "window": [1, 2.5]}


@pytest.mark.parametrize("text,error", [
    ("{not json", "message 2: not JSON ("),
    ("[1, 2]", "message 2: no node name"),
    ('{"node": 3, "parameters": {}}', "message 2: no node name"),
    ('{"node": "ctl", "parameters": [1]}', "message 2: node 'ctl': no parameters"),
    ('{"node": "ctl", "changed_at_ns": 1.5, "changed": {}}', "message 2: node 'ctl': a change without an integer"),
    ('{"node": "ctl", "changed_at_ns": true, "changed": {}}', "message 2: node 'ctl': a change without an integer"),
    ('{"node": "ctl", "changed_at_ns": 10, "changed": [1]}', "message 2: node 'ctl': a change without an integer"),
])
def test_a_damaged_message_is_named_by_its_place_and_what_is_wrong(text, error):
    with pytest.raises(rd.DamagedDescription) as err:
        rd.run_info([rd.message("drv", {}, ()), text])
    assert str(err.value).startswith(error)


@pytest.mark.parametrize("sim,error", [
    ({"run_settings": "{bad"}, "the sim's run_settings are not JSON ("),
    ({"run_settings": 5}, "the sim's run_settings are not JSON ("),
    ({"window": [0.0]}, "the sim's window [0.0] is not two numbers"),
    ({"window": "0,1"}, "the sim's window '0,1' is not two numbers"),
    ({"window": [0.0, True]}, "the sim's window [0.0, True] is not two numbers"),
    ({"window": [0.0, "1"]}, "the sim's window [0.0, '1'] is not two numbers"),
])
def test_a_sim_whose_description_fields_are_damaged_is_refused(sim, error):
    with pytest.raises(rd.DamagedDescription) as err:
        rd.run_info([rd.message("sim", sim, ())])
    assert str(err.value).startswith(error)
