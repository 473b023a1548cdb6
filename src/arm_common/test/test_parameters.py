import math

import pytest

from arm_common.parameters import Param, ParameterError, check, check_change, markdown_table, validate
from arm_sim.parameters import sim_schema

SIM_PARAMETERS = sim_schema("flex2")
SCHEMA = (Param("limit", "float", math.inf, "a live limit", "A", min=0.0, allow_inf=True, live=True),
          Param("duration", "float", 20.0, "fixed at start", "s", min=1e-6))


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


def test_only_live_parameters_change_and_by_the_same_rules_as_at_start():
    assert check_change(SCHEMA, "limit", 5) == 5.0
    with pytest.raises(ParameterError, match=r"'limit' = -1.0 is invalid: allowed a number in \[0.0, inf\]"):
        check_change(SCHEMA, "limit", -1.0)
    with pytest.raises(ParameterError, match="read-only.*live parameters: limit"):
        check_change(SCHEMA, "duration", 5.0)
    with pytest.raises(ParameterError, match="a declared parameter"):
        check_change(SCHEMA, "no_such", 1.0)


def test_a_param_of_an_unknown_type_is_refused_when_declared():
    with pytest.raises(ValueError) as err:
        Param("x", "double", 0.0, "x")
    assert str(err.value) == ("Param x: type must be one of ('float', 'int', 'bool', 'str', 'float_array', "
                              "'str_array')")


@pytest.mark.parametrize("param,text", [
    (Param("a", "float", 0.0, "a"), "a number"),
    (Param("a", "int", 0, "a", min=1), "an integer in [1, inf]"),
    (Param("a", "float", 0.0, "a", max=2.5, unit="s"), "a number in [-inf, 2.5] [s]"),
    (Param("a", "bool", True, "a"), "true or false"),
    (Param("a", "str", "x", "a"), "a string"),
    (Param("a", "str", "x", "a", choices=("x", "y")), "one of 'x', 'y'"),
    (Param("a", "float_array", [], "a", min=0.0, max=1.0, length=3), "a list of numbers in [0.0, 1.0] of length 3"),
    (Param("a", "str_array", [], "a"), "a list of strings"),
    (Param("a", "float", 1.0, "a", min=0.0, allow_inf=True, unit="A"), "a number in [0.0, inf] (or inf: unlimited) [A]"),
])
def test_what_a_parameter_allows_is_said_in_words(param, text):
    assert param.allowed() == text


def test_numbers_within_their_bounds_inclusive():
    p = Param("x", "float", 0.0, "x", min=-1.0, max=1.0)
    assert check(p, -1) == -1.0 and check(p, 1.0) == 1.0
    for bad in (-1.0001, 1.0001):
        with pytest.raises(ParameterError):
            check(p, bad)
    whole = Param("n", "int", 1, "n", min=0, max=10)
    assert check(whole, 3.0) == 3 and isinstance(check(whole, 3.0), int)
    with pytest.raises(ParameterError):
        check(whole, 11)
    with pytest.raises(ParameterError):
        check(whole, True)


def test_an_unlimited_value_ignores_the_upper_bound_but_never_counts_as_minus_infinity():
    p = Param("limit", "float", math.inf, "a limit", min=0.0, max=10.0, allow_inf=True)
    assert check(p, math.inf) == math.inf
    with pytest.raises(ParameterError):
        check(p, -math.inf)
    with pytest.raises(ParameterError):
        check(p, math.nan)


def test_bools_and_strings_are_only_themselves():
    assert check(Param("b", "bool", False, "b"), True) is True
    for bad in (1, "true", None):
        with pytest.raises(ParameterError):
            check(Param("b", "bool", False, "b"), bad)
    assert check(Param("s", "str", "", "s"), "pd") == "pd"
    with pytest.raises(ParameterError):
        check(Param("s", "str", "", "s"), 3)
    with pytest.raises(ParameterError, match=r"allowed one of 'pd', 'pid'$"):
        check(Param("s", "str", "pd", "s", choices=("pd", "pid")), "pi")


def test_arrays_are_lists_of_their_type_and_a_string_is_no_array():
    floats = Param("w", "float_array", [], "w", min=0.0)
    assert check(floats, (1, 2.5)) == [1.0, 2.5] and check(floats, []) == []
    for bad in ("12", b"12", 3, [1.0, -1.0], [1.0, "2"]):
        with pytest.raises(ParameterError):
            check(floats, bad)
    names = Param("n", "str_array", [], "n", length=2)
    assert check(names, ("a", "b")) == ["a", "b"]
    for bad in (["a", 1], ["a"], "ab"):
        with pytest.raises(ParameterError):
            check(names, bad)


def test_the_error_keeps_the_name_the_value_and_what_is_allowed():
    err = ParameterError("Ts", -1.0, "a number")
    assert (err.name, err.value, err.allowed) == ("Ts", -1.0, "a number") and isinstance(err, ValueError)
    assert str(err) == "parameter 'Ts' = -1.0 is invalid: allowed a number"


def test_an_unknown_name_lists_the_declared_ones_sorted():
    with pytest.raises(ParameterError) as err:
        validate(SCHEMA, {"limt": 1.0})
    assert str(err.value).endswith("allowed a declared parameter: duration, limit")


def test_counters_start_at_zero_and_add():
    from arm_common.parameters import Counters
    c = Counters()
    assert c["rejected"] == 0 and c.values == {}
    c.add("rejected")
    c.add("rejected", 2)
    c.add("stale")
    assert c["rejected"] == 3 and c.values == {"rejected": 3, "stale": 1}


def test_every_control_period_has_one_lower_bound():
    from arm_common.parameters import MIN_TS, control_period
    assert MIN_TS == 1e-9
    p = control_period()
    assert (p.name, p.type, p.default, p.unit, p.min, p.max, p.description) == \
        ("Ts", "float", 1e-3, "s", 1e-9, 0.1, "control period")
    q = control_period("the sampling period", default=0.01, max=1.0)
    assert (q.default, q.max, q.min, q.description) == (0.01, 1.0, 1e-9, "the sampling period")


def test_a_markdown_row_per_parameter():
    table = markdown_table(SCHEMA).splitlines()
    assert table[:2] == ["| parameter | type | default | unit | allowed | description |", "|---|---|---|---|---|---|"]
    assert table[2] == "| `limit` | float | `inf` | A | a number in [0.0, inf] (or inf: unlimited) [A] | a live limit |"
    assert len(table) == 4


def test_a_param_is_immutable_and_a_row_without_a_unit_leaves_its_cell_empty():
    import dataclasses
    p = Param("n", "int", 3, "a count")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.default = 4
    assert markdown_table((p,)).splitlines()[2] == "| `n` | int | `3` |  | an integer | a count |"


def test_a_change_to_an_unknown_or_read_only_parameter_says_exactly_what_can_change():
    two_live = SCHEMA + (Param("gain", "float", 1.0, "a gain", live=True),)
    with pytest.raises(ParameterError) as err:
        check_change(two_live, "nope", 1.0)
    assert str(err.value) == "parameter 'nope' = 1.0 is invalid: allowed a declared parameter: duration, gain, limit"
    with pytest.raises(ParameterError) as err:
        check_change(two_live, "duration", 1.0)
    assert str(err.value).endswith("allowed no change while the node runs (read-only); live parameters: limit, gain")
    with pytest.raises(ParameterError) as err:
        check_change(SCHEMA[1:], "duration", 1.0)
    assert str(err.value).endswith("(read-only); live parameters: none")
