"""Numbers read from XML attributes, each checked where it is read so that the error names its field."""
from __future__ import annotations

import math

from arm_urdf.errors import UrdfError


def number(text: str | None, path, field: str, *, low: float = -math.inf, high: float = math.inf,
           low_open: bool = False, finite: bool = True) -> float:
    """The float in `text`, within [low, high] (or (low, high] when `low_open`).

    `finite=False` also accepts ``inf`` (a limit that is not there). NaN and −inf are never accepted.
    """
    allowed = _interval(low, high, low_open, finite)
    if text is None:
        raise UrdfError(path, field, "missing", allowed)
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise UrdfError(path, field, f"{text!r} is not a number", allowed) from None
    too_low = value <= low if low_open else value < low
    if math.isnan(value) or (finite and math.isinf(value)) or value == -math.inf or too_low or value > high:
        raise UrdfError(path, field, f"{text!r} is out of range", allowed)
    return value


def vector(text: str | None, path, field: str, size: int, *, low: float = -math.inf) -> tuple[float, ...]:
    """`size` finite floats separated by whitespace, each ≥ low."""
    parts = (text or "").split()
    allowed = f"{size} numbers separated by spaces" + ("" if low == -math.inf else f", each >= {low:g}")
    if len(parts) != size:
        raise UrdfError(path, field, f"{text!r} has {len(parts)} values", allowed)
    values = []
    for part in parts:
        try:
            value = float(part)
        except ValueError:
            raise UrdfError(path, field, f"{part!r} is not a number", allowed) from None
        if not math.isfinite(value) or value < low:
            raise UrdfError(path, field, f"{part!r} is out of range", allowed)
        values.append(value)
    return tuple(values)


def _interval(low: float, high: float, low_open: bool, finite: bool) -> str:
    """The allowed values in words, e.g. '> 0 and <= 1000' or 'a finite number'."""
    bounds = []
    if low != -math.inf:
        bounds.append(f"{'>' if low_open else '>='} {low:g}")
    if high != math.inf:
        bounds.append(f"<= {high:g}")
    kind = "a finite number" if finite else "a number or inf"
    return kind if not bounds else f"{kind} {' and '.join(bounds)}"
