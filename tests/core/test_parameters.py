import math

import pytest

from arm_common.parameters import Param, ParameterError, check, markdown_table, validate
from arm_sim.parameters import sim_schema

SIM_PARAMETERS = sim_schema("flex2")


def test_defaults_fill_in_and_ints_pass_as_floats():
    values = validate(SIM_PARAMETERS, {"duration": 20})
    assert values["duration"] == 20.0 and isinstance(values["duration"], float)
    assert values["variant"] == "published"


@pytest.mark.parametrize("name,value,fragment", [
    ("Ts", -1.0, "[1e-09, 0.1]"), ("Ts", float("nan"), "a number"), ("variant", "x", "'published'"),
    ("substeps", 2.5, "an integer"), ("duration", "20", "a number"), ("Tss", 1, "a declared parameter")])
def test_bad_values_name_the_parameter_and_the_allowed_range(name, value, fragment):
    with pytest.raises(ParameterError) as err:
        validate(SIM_PARAMETERS, {name: value})
    assert f"'{name}'" in str(err.value) and fragment in str(err.value)


def test_inf_only_where_declared_unlimited():
    p = Param("limit", "float", math.inf, "a limit", "A", min=0.0, allow_inf=True)
    assert check(p, math.inf) == math.inf
    with pytest.raises(ParameterError):
        check(p, -math.inf)
    with pytest.raises(ParameterError):
        check(Param("x", "float", 0.0, "x"), math.inf)


def test_bool_is_not_a_number_and_arrays_check_length():
    with pytest.raises(ParameterError):
        check(Param("x", "float", 0.0, "x"), True)
    arr = Param("w", "float_array", [0.0, 0.0], "w", length=2)
    assert check(arr, [1, 2]) == [1.0, 2.0]
    with pytest.raises(ParameterError):
        check(arr, [1.0])


def test_schema_renders_as_a_markdown_table():
    table = markdown_table(SIM_PARAMETERS)
    assert "| `Ts` | float | `0.001` | s |" in table
