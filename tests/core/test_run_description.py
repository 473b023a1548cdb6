"""The run's description on /arm/run_description and the live parameters' rules, without ROS."""
import json
import math

import numpy as np
import pytest

from arm_common import run_description as rd
from arm_common import scenarios, system
from arm_common.parameters import Param, ParameterError, check_change

SCHEMA = (Param("limit", "float", math.inf, "a live limit", "A", min=0.0, allow_inf=True, live=True),
          Param("duration", "float", 20.0, "fixed at start", "s", min=1e-6))


def test_only_live_parameters_change_and_by_the_same_rules_as_at_start():
    assert check_change(SCHEMA, "limit", 5) == 5.0
    with pytest.raises(ParameterError, match=r"'limit' = -1.0 is invalid: allowed a number in \[0.0, inf\]"):
        check_change(SCHEMA, "limit", -1.0)
    with pytest.raises(ParameterError, match="read-only.*live parameters: limit"):
        check_change(SCHEMA, "duration", 5.0)
    with pytest.raises(ParameterError, match="a declared parameter"):
        check_change(SCHEMA, "no_such", 1.0)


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
    from arm_control.flex2 import gains
    from arm_control.flex2.parameters import LQR_PID_PARAMETERS
    defaults = {p.name: p.default for p in LQR_PID_PARAMETERS}
    assert np.array_equal(np.diag(defaults["lqr_Q"]), gains.PUBLISHED_Q)
    assert np.array_equal(np.diag(defaults["lqr_R"]), gains.PUBLISHED_R)
    assert np.array_equal(np.diag(defaults["dlqr_Q"]), gains.DLQR_Q)
    assert np.array_equal(np.diag(defaults["dlqr_R"]), gains.DLQR_R)


def test_the_default_set_point_is_section_3_1s_and_another_is_held():
    from arm_control.flex2.parameters import REFERENCE_PARAMETERS
    from arm_control.flex2.references import POINT, reference
    (set_point,) = [p.default for p in REFERENCE_PARAMETERS if p.name == "set_point"]
    assert tuple(set_point) == POINT
    x, rate = reference("point", 3.0, [0.9, 1.2])
    assert x.tolist() == [0.9, 0.0, 1.2, 0.0, 0.9, 0.0, 1.2, 0.0] and not rate.any()
