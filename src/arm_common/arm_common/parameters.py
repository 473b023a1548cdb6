"""Declared, validated node parameters: one schema per node, the single source for defaults, bounds, docs.

A schema is a tuple of `Param`. `validate(schema, values)` is plain Python (unit-tested without ROS);
`arm_common.node_runtime.declare_parameters` applies it to an rclpy node and stops the node with exit code 2,
naming the parameter, its value and the allowed range, when a value is wrong.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable

# The shortest control period a schema admits: the flex2 zoh study measures stability limits down to tens of
# nanoseconds (its most demanding case is about 40 ns).
MIN_TS = 1e-9

TYPES = ("float", "int", "bool", "str", "float_array", "str_array")


class ParameterError(ValueError):
    """A parameter value outside its declared type, range or choices."""

    def __init__(self, name: str, value: Any, allowed: str):
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"parameter '{name}' = {value!r} is invalid: allowed {allowed}")


@dataclass(frozen=True)
class Param:
    name: str
    type: str
    default: Any
    description: str
    unit: str = ""
    min: float | None = None          # inclusive bounds, for numbers and for each array element
    max: float | None = None
    choices: tuple = ()
    length: int | None = None         # required length of an array ('' arrays allowed when None)
    allow_inf: bool = False           # +inf as "unlimited"
    live: bool = False                # may change while the node runs (`ros2 param set`); else read-only

    def __post_init__(self):
        if self.type not in TYPES:
            raise ValueError(f"Param {self.name}: type must be one of {TYPES}")

    def allowed(self) -> str:
        if self.choices:
            return "one of " + ", ".join(map(repr, self.choices))
        lo = "-inf" if self.min is None else repr(self.min)
        hi = "inf" if self.max is None else repr(self.max)
        text = {"float": "a number", "int": "an integer", "bool": "true or false", "str": "a string",
                "float_array": "a list of numbers", "str_array": "a list of strings"}[self.type]
        if self.min is not None or self.max is not None:
            text += f" in [{lo}, {hi}]"
        if self.length is not None:
            text += f" of length {self.length}"
        if self.allow_inf:
            text += " (or inf: unlimited)"
        return text + (f" [{self.unit}]" if self.unit else "")


def _number(p: Param, value: Any, whole: bool) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(p.name, value, p.allowed())
    if whole and not float(value).is_integer():
        raise ParameterError(p.name, value, p.allowed())
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not (p.allow_inf and v > 0)):
        raise ParameterError(p.name, value, p.allowed())
    if not math.isinf(v) and ((p.min is not None and v < p.min) or (p.max is not None and v > p.max)):
        raise ParameterError(p.name, value, p.allowed())
    return int(v) if whole else v


def check(p: Param, value: Any) -> Any:
    """The value, normalised to the declared type, or ParameterError."""
    if p.type == "float":
        out = _number(p, value, whole=False)
    elif p.type == "int":
        out = _number(p, value, whole=True)
    elif p.type == "bool":
        if not isinstance(value, bool):
            raise ParameterError(p.name, value, p.allowed())
        out = value
    elif p.type == "str":
        if not isinstance(value, str):
            raise ParameterError(p.name, value, p.allowed())
        out = value
    else:
        if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
            raise ParameterError(p.name, value, p.allowed())
        items = list(value)
        if p.length is not None and len(items) != p.length:
            raise ParameterError(p.name, value, p.allowed())
        if p.type == "float_array":
            out = [_number(p, v, whole=False) for v in items]
        else:
            if not all(isinstance(v, str) for v in items):
                raise ParameterError(p.name, value, p.allowed())
            out = items
    if p.choices and out not in p.choices:
        raise ParameterError(p.name, value, p.allowed())
    return out


def validate(schema: Iterable[Param], values: dict) -> dict:
    """Defaults filled in, every value checked; unknown names are an error (a typo must not pass silently)."""
    schema = tuple(schema)
    known = {p.name: p for p in schema}
    for name in values:
        if name not in known:
            raise ParameterError(name, values[name], "a declared parameter: " + ", ".join(sorted(known)))
    return {p.name: check(p, values.get(p.name, p.default)) for p in schema}


def check_change(schema: Iterable[Param], name: str, value: Any) -> Any:
    """A change asked for while the node runs: the value checked like a start-up one, and only for a
    parameter declared `live` (the others are read-only). ParameterError says why not."""
    known = {p.name: p for p in schema}
    if name not in known:
        raise ParameterError(name, value, "a declared parameter: " + ", ".join(sorted(known)))
    p = known[name]
    if not p.live:
        raise ParameterError(name, value, "no change while the node runs (read-only); live parameters: "
                             + (", ".join(q.name for q in known.values() if q.live) or "none"))
    return check(p, value)


def markdown_table(schema: Iterable[Param]) -> str:
    """The schema rendered for the docs."""
    rows = ["| parameter | type | default | unit | allowed | description |", "|---|---|---|---|---|---|"]
    for p in schema:
        rows.append(f"| `{p.name}` | {p.type} | `{p.default!r}` | {p.unit} | {p.allowed()} | {p.description} |")
    return "\n".join(rows)


@dataclass
class Counters:
    """Named event counters a node reports on /diagnostics (rejected inputs, stale messages...)."""
    values: dict = field(default_factory=dict)

    def add(self, name: str, n: int = 1) -> None:
        self.values[name] = self.values.get(name, 0) + n

    def __getitem__(self, name: str) -> int:
        return self.values.get(name, 0)


def control_period(description: str = "control period", default: float = 1e-3, max: float = 0.1,
                   min: float = MIN_TS) -> Param:
    """The `Ts` parameter every node with a control period declares (one declaration, one lower bound)."""
    return Param("Ts", "float", default, description, "s", min=min, max=max)
