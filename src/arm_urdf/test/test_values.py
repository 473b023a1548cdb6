"""Numbers read from XML attributes: a float within its interval, a vector of a fixed size, and the one line that
names the field and the interval in words when the text is not one."""

import pytest

from arm_urdf.errors import UrdfError
from arm_urdf.values import number, vector


def refusal(call) -> str:
    with pytest.raises(UrdfError) as caught:
        call()
    return str(caught.value)


def test_number_reads_a_float():
    assert number("2.5", None, "f") == 2.5
    assert number(" -1e-3 ", None, "f") == -1e-3
    assert number("7", None, "f", finite=False) == 7.0


@pytest.mark.parametrize("kwargs, text", [
    ({"low": 0.0}, "0"), ({"high": 5.0}, "5"), ({"low": 0.0, "high": 0.0}, "0"),
    ({"low": 0.0, "low_open": True}, "1e-300"), ({"finite": False}, "inf"), ({"low": 1.0, "finite": False}, "inf"),
])
def test_number_accepts_the_edges_of_its_interval(kwargs, text):
    assert number(text, None, "f", **kwargs) == float(text)


@pytest.mark.parametrize("kwargs, text, allowed", [
    ({"low": 0.0, "low_open": True}, "0", "a finite number > 0"),
    ({"low": 0.0, "low_open": True}, "-1", "a finite number > 0"),
    ({"low": 0.0}, "-1e-300", "a finite number >= 0"),
    ({"low": 0.0, "high": 2.0}, "3", "a finite number >= 0 and <= 2"),
    ({"low": 0.0, "high": 2.0}, "2.0000001", "a finite number >= 0 and <= 2"),
    ({"high": 5.0}, "6", "a finite number <= 5"),
    ({}, "inf", "a finite number"),
    ({}, "-inf", "a finite number"),
    ({}, "nan", "a finite number"),
    ({"finite": False}, "-inf", "a number or inf"),
    ({"finite": False}, "nan", "a number or inf"),
    ({"low": 1.0, "high": 1e3, "low_open": True}, "1", "a finite number > 1 and <= 1000"),
])
def test_number_refuses_what_lies_outside_naming_the_interval(kwargs, text, allowed):
    assert refusal(lambda: number(text, "a.urdf", "f", **kwargs)) == \
        f"a.urdf: f: {text!r} is out of range (allowed: {allowed})"


def test_number_refuses_a_text_that_is_not_a_number_or_is_missing():
    assert refusal(lambda: number("x", None, "f", high=5.0, finite=False)) == \
        "<string>: f: 'x' is not a number (allowed: a number or inf <= 5)"
    assert refusal(lambda: number("", None, "f")) == "<string>: f: '' is not a number (allowed: a finite number)"
    assert refusal(lambda: number(None, "a.urdf", "joint 'j' <limit lower>", low=-1.0)) == \
        "a.urdf: joint 'j' <limit lower>: missing (allowed: a finite number >= -1)"


def test_number_errors_keep_the_path_and_the_field():
    with pytest.raises(UrdfError) as caught:
        number("x", "a.urdf", "joint 'j' <limit effort>")
    assert (caught.value.path, caught.value.field) == ("a.urdf", "joint 'j' <limit effort>")


def test_number_bounds_print_in_the_shortest_form():
    assert "(allowed: a finite number >= 1e-06 and <= 1e+12)" in \
        refusal(lambda: number("0", None, "f", low=1e-6, high=1e12))
    assert "(allowed: a finite number >= 0.25)" in refusal(lambda: number("0", None, "f", low=0.25))


def test_vector_reads_a_fixed_number_of_values():
    assert vector("1 2.5  -3", None, "v", 3) == (1.0, 2.5, -3.0)
    assert vector("\t4\n5 ", None, "v", 2) == (4.0, 5.0)
    assert vector("0 0", None, "v", 2, low=0.0) == (0.0, 0.0)
    assert isinstance(vector("1", None, "v", 1), tuple)


def test_vector_refuses_another_count():
    assert refusal(lambda: vector("1 2", "a.urdf", "v", 3)) == \
        "a.urdf: v: '1 2' has 2 values (allowed: 3 numbers separated by spaces)"
    assert refusal(lambda: vector("1 2 3 4", None, "v", 3)) == \
        "<string>: v: '1 2 3 4' has 4 values (allowed: 3 numbers separated by spaces)"
    assert refusal(lambda: vector(None, None, "v", 3)) == \
        "<string>: v: None has 0 values (allowed: 3 numbers separated by spaces)"


def test_vector_refuses_a_part_that_is_not_a_number_or_out_of_range():
    assert refusal(lambda: vector("1 a", None, "v", 2, low=0.0)) == \
        "<string>: v: 'a' is not a number (allowed: 2 numbers separated by spaces, each >= 0)"
    assert refusal(lambda: vector("1 -1", None, "v", 2, low=0.0)) == \
        "<string>: v: '-1' is out of range (allowed: 2 numbers separated by spaces, each >= 0)"
    assert refusal(lambda: vector("0.5 0.25", None, "v", 2, low=0.5)) == \
        "<string>: v: '0.25' is out of range (allowed: 2 numbers separated by spaces, each >= 0.5)"
    for bad in ("nan", "inf", "-inf"):
        assert refusal(lambda: vector(f"{bad} 1", None, "v", 2)) == \
            f"<string>: v: {bad!r} is out of range (allowed: 2 numbers separated by spaces)"
