"""Strict JSON (arm_common.strict_json): no NaN or Infinity token, non-finite numbers as strings and back."""
import json
import math

import numpy as np
import pytest

from arm_common import strict_json


def strict_parse(text: str):
    """RFC 8259's grammar: Python's json with its NaN/Infinity extension refused."""
    def refuse(token):
        raise ValueError(token)
    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_become_strings_that_a_strict_parser_reads():
    value = {"window": [0.0, math.inf], "low": -math.inf, "bad": math.nan, "n": 3, "x": 1.5, "s": "a", "b": True}
    text = strict_json.dumps(value, sort_keys=True)
    assert strict_parse(text) == {"window": [0.0, "inf"], "low": "-inf", "bad": "nan", "n": 3, "x": 1.5, "s": "a",
                                  "b": True}
    with pytest.raises(ValueError):
        strict_parse(json.dumps(value))   # what Python writes by default is not JSON


def test_reading_back_gives_the_numbers_again():
    back = strict_json.loads(strict_json.dumps({"w": [0.0, math.inf], "m": [-math.inf], "q": math.nan, "t": (1, 2)}))
    assert back["w"] == [0.0, math.inf] and back["m"] == [-math.inf] and math.isnan(back["q"])
    assert back["t"] == [1, 2]
    assert strict_json.loads('{"old": Infinity}') == {"old": math.inf}   # a recording made before stays readable


def test_numpy_values_are_written_as_plain_numbers():
    text = strict_json.dumps({"k": np.array([1.0, np.inf]), "f": np.float32(0.5), "d": np.float64(-np.inf)})
    assert strict_parse(text) == {"k": [1.0, "inf"], "f": 0.5, "d": "-inf"}
    assert strict_parse(strict_json.dumps({"p": object.__new__(type("P", (), {"__str__": lambda s: "p!"}))})) == \
        {"p": "p!"}


def test_options_pass_through_and_other_strings_are_left_alone():
    assert strict_json.dumps({"b": 1, "a": 2}, sort_keys=True) == '{"a": 2, "b": 1}'
    assert strict_json.restore({"name": "infinite", "v": ["Inf", "inf"]}) == {"name": "infinite", "v": ["Inf", math.inf]}
    assert strict_json.encoded((math.inf, {"k": (-math.inf,)})) == ["inf", {"k": ["-inf"]}]
