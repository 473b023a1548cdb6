"""The sim's parameter schema (arm_sim.parameters): the common parameters, the system's plant's own after
them, and the run's settings as a JSON object."""
import math

import pytest

from arm_common import system
from arm_common.parameters import ParameterError, validate
from arm_sim.parameters import SIM_COMMON_PARAMETERS, check_run_settings, sim_schema, system_parameter


def test_the_system_parameter_chooses_a_registered_system_flex2_by_default():
    p = system_parameter()
    assert (p.name, p.type, p.default, p.choices) == ("system", "str", "flex2", system.names())


@pytest.mark.parametrize("name", ["flex1", "flex2"])
def test_a_systems_schema_is_the_system_the_common_parameters_then_its_plants(name):
    schema = sim_schema(name)
    plant = system.get(name).load("sim_parameters")
    assert schema == (system_parameter(),) + SIM_COMMON_PARAMETERS + plant
    assert len({p.name for p in schema}) == len(schema)                 # no parameter declared twice


def test_an_unknown_system_has_no_schema():
    with pytest.raises(system.UnknownSystem):
        sim_schema("no_such_arm")


def test_by_default_a_sim_started_by_hand_runs_flex2s_published_case_deterministically():
    c = validate(sim_schema("flex2"), {})
    assert c["clock"] == "lockstep"                              # deterministic by default (docs/architecture.md)
    assert (c["command"], c["Ts"], c["duration"]) == ("policy", 0.001, 20.0)   # Table 3: policy, 1 ms, 20 s
    assert c["wait_for_nodes"] == "auto" and c["scenario"] == "" and c["run_settings"] == "{}"   # started by hand
    assert c["window"] == [0.0, math.inf]                       # the whole run


@pytest.mark.parametrize("name,value", [("clock", "wall"), ("realtime_gc", "off"), ("command", "torque"),
                                        ("duration", 0.0), ("display_hz", -1.0), ("realtime_priority", 100),
                                        ("window", [0.0]), ("retransmit_s", 0.001)])
def test_values_outside_their_choices_or_bounds_are_refused(name, value):
    with pytest.raises(ParameterError, match=f"'{name}'"):
        validate(SIM_COMMON_PARAMETERS, {name: value})


def test_the_run_settings_are_a_json_object():
    check_run_settings({"run_settings": '{"Ts": 0.001, "controller": "pd"}'})
    check_run_settings({"run_settings": "{}"})
    for text in ("[1, 2]", "{not json", "3", "", "null"):
        with pytest.raises(ParameterError) as err:
            check_run_settings({"run_settings": text})
        assert str(err.value) == (f"parameter 'run_settings' = {text!r} is invalid: allowed a JSON object "
                                  "(the scenario's settings)")


def test_the_schema_is_the_published_reference(published_rows):
    """docs/parameters.md (its "shared: sim" table, as arm_bringup.params_doc writes a schema) is what a user
    reads: every name, type, default, unit, bound, choice, liveness and description, in order."""
    from arm_bringup.params_doc import table
    assert table((system_parameter(),) + SIM_COMMON_PARAMETERS)[2:] == published_rows("shared: sim")
