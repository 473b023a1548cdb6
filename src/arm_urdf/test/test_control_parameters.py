"""arm_urdf.control_parameters: the schemas of the generic reference, lqr_pid and feedforward nodes for an arm from
a URDF, as docs/urdf.md states them and docs/parameters.md publishes them."""
import math

import pytest

from arm_bringup.params_doc import table
from arm_common.parameters import ParameterError, check_change, validate
from arm_urdf import control_parameters as cp
from arm_urdf.parameters import URDF_MODEL_PARAMETERS

MODEL = [p.name for p in URDF_MODEL_PARAMETERS]


def test_the_references_and_the_laws():
    assert cp.REFERENCES == ("hold", "point", "trajectory")
    assert cp.CONTROLLERS == ("lqr", "pd_gravity", "computed_torque")


def test_the_reference_holds_by_default_and_moves_in_a_second_from_half_a_second():
    schema = cp.URDF_REFERENCE_PARAMETERS
    assert [p.name for p in schema] == MODEL + ["q0", "set_point", "reference", "move_start", "move_time",
                                                "trajectory", "Ts"]
    values = validate(schema, {})
    assert {k: values[k] for k in ("q0", "set_point", "reference", "move_start", "move_time", "trajectory", "Ts")} \
        == {"q0": [], "set_point": [], "reference": "hold", "move_start": 0.5, "move_time": 1.0, "trajectory": "",
            "Ts": 1e-3}
    assert {p.name: p.unit for p in schema if p.name in ("move_start", "move_time", "Ts", "q0")} == \
        {"q0": "rad, m", "move_start": "s", "move_time": "s", "Ts": "s"}


def test_the_feedback_designs_a_discrete_lqr_by_brysons_rule_at_one_percent():
    schema = cp.URDF_FEEDBACK_PARAMETERS
    assert [p.name for p in schema] == MODEL + ["q0", "set_point", "controller", "integral", "lqr_design",
                                                "position_fraction", "integral_time", "bandwidth", "command", "Ts",
                                                "current_limit", "trajectory"]
    values = validate(schema, {})
    assert {k: values[k] for k in ("controller", "integral", "lqr_design", "position_fraction", "integral_time",
                                   "bandwidth", "command", "Ts", "current_limit", "trajectory")} == \
        {"controller": "lqr", "integral": False, "lqr_design": "discrete", "position_fraction": 0.01,
         "integral_time": 1.0, "bandwidth": [], "command": "zoh", "Ts": 1e-3, "current_limit": math.inf,
         "trajectory": ""}
    assert validate(schema, {"current_limit": math.inf})["current_limit"] == math.inf
    assert {p.name: p.unit for p in schema if p.name in ("integral_time", "bandwidth", "current_limit")} == \
        {"integral_time": "s", "bandwidth": "rad/s", "current_limit": "A"}


def test_the_feedforward_holds_only_the_model():
    assert cp.URDF_FEEDFORWARD_PARAMETERS == URDF_MODEL_PARAMETERS


def test_only_the_set_point_changes_while_the_nodes_run():
    for schema in (cp.URDF_REFERENCE_PARAMETERS, cp.URDF_FEEDBACK_PARAMETERS):
        assert [p.name for p in schema if p.live] == ["set_point"]
        assert check_change(schema, "set_point", [0.1, 0.2]) == [0.1, 0.2]
        with pytest.raises(ParameterError, match="read-only"):
            check_change(schema, "q0", [0.1])


@pytest.mark.parametrize("name, good, bad", [
    ("q0", [[-1e4, 1e4]], [[1e4 + 1], [-1e4 - 1]]),
    ("set_point", [[-1e4, 1e4]], [[1e4 + 1], [-1e4 - 1]]),
    ("reference", ["hold", "point", "trajectory"], ["quintic"]),
    ("move_start", [0.0, 1e5], [-1e-9, 1e5 + 1]),
    ("move_time", [1e-3, 1e5], [0.9e-3, 1e5 + 1]),
])
def test_the_reference_ranges(name, good, bad):
    for value in good:
        assert validate(cp.URDF_REFERENCE_PARAMETERS, {name: value})[name] == value
    for value in bad:
        with pytest.raises(ParameterError, match=f"'{name}'"):
            validate(cp.URDF_REFERENCE_PARAMETERS, {name: value})


@pytest.mark.parametrize("name, good, bad", [
    ("controller", ["lqr", "pd_gravity", "computed_torque"], ["pid"]),
    ("lqr_design", ["continuous", "discrete"], ["zoh"]),
    ("position_fraction", [1e-6, 1.0], [0.9e-6, 1.0 + 1e-9]),
    ("integral_time", [1e-3, 1e4], [0.9e-3, 1e4 + 1]),
    ("bandwidth", [[1e-3, 1e6]], [[0.9e-3], [1e6 + 1]]),
    ("command", ["zoh"], ["policy"]),
    ("current_limit", [0.0, 5.0], [-1e-9]),
    ("integral", [True], [1]),
])
def test_the_feedback_ranges(name, good, bad):
    for value in good:
        assert validate(cp.URDF_FEEDBACK_PARAMETERS, {name: value})[name] == value
    for value in bad:
        with pytest.raises(ParameterError, match=f"'{name}'"):
            validate(cp.URDF_FEEDBACK_PARAMETERS, {name: value})


@pytest.mark.parametrize("heading, schema", [
    ("urdf: reference", cp.URDF_REFERENCE_PARAMETERS), ("urdf: lqr_pid", cp.URDF_FEEDBACK_PARAMETERS),
    ("shared: reference", cp.URDF_REFERENCE_PARAMETERS), ("shared: lqr_pid", cp.URDF_FEEDBACK_PARAMETERS)])
def test_every_parameter_is_as_docs_parameters_md_publishes_it(published, heading, schema):
    """The urdf section publishes the system's own rows, the shared one the period and the limit every system's
    node takes (beside `system`): each row begins with the schema's rendering."""
    rows = published(heading)
    rendered = {p.name: row for p, row in zip(schema, table(schema)[2:])}
    mine = [name for name in rows if name in rendered]
    assert mine == [p.name for p in schema if (p.name in ("Ts", "current_limit")) == heading.startswith("shared")]
    for name in mine:
        assert rows[name].startswith(rendered[name][:-1]), name
