"""JSON that every parser reads: what the nodes publish and the run's files hold, without NaN or Infinity.

RFC 8259 has no non-finite numbers; Python's `json` writes `Infinity` and `NaN` by default, which a
JavaScript reader (Foxglove's panels) and other strict parsers refuse. A parameter may well be infinite (an
unlimited current, the whole run's window [0, inf]), so a non-finite float is written as the string "inf",
"-inf" or "nan", which `float()` reads back, and `restore` turns those strings into floats again. No ROS here.
"""
from __future__ import annotations

import json
import math

NON_FINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}


def encoded(value):
    """`value` with every non-finite float (numpy's too) replaced by its NON_FINITE string, containers
    copied (tuples become lists, as JSON has no tuples)."""
    if isinstance(value, dict):
        return {k: encoded(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [encoded(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else repr(float(value))   # 'inf' or '-inf' (numpy's too)
    return value


def _numpy_plain(value):
    """The `default` of json.dumps: a numpy scalar or array as its Python value, anything else as its text."""
    if hasattr(value, "tolist"):
        return encoded(value.tolist())
    return str(value)


def dumps(value, **options) -> str:
    """Strict JSON text of `value` (json.dumps' options otherwise; raises ValueError on nothing)."""
    return json.dumps(encoded(value), allow_nan=False, default=_numpy_plain, **options)


def restore(value):
    """The inverse of `encoded`: every "inf", "-inf" or "nan" string back to its float."""
    if isinstance(value, dict):
        return {k: restore(v) for k, v in value.items()}
    if isinstance(value, list):
        return [restore(v) for v in value]
    if isinstance(value, str) and value in NON_FINITE:
        return NON_FINITE[value]
    return value


def loads(text: str):
    """`text` parsed and `restore`d (ValueError: not JSON). Python's own NaN and Infinity tokens are still
    read: a recording made before its writers were strict stays readable."""
    return restore(json.loads(text))
