"""Our URDF namespace, ``urn:arm-stack:urdf:1``: what no URDF form carries about a joint's motor and spring.

Inside an ``<actuator>`` of either transmission form (prefix ``arm`` in the examples)::

    <actuator name="m1">
      <arm:motor torque_constant="0.1" rotor_inertia="1.5e-5" current_limit="10"/>
      <arm:elastic stiffness="2e4" damping="5"/>
    </actuator>

`FIELDS` is the one table of every attribute: the parser validates against it and `markdown_table` renders it
for the docs. The motor's numbers are on the motor side, before the reduction N; the spring's on the link side.
An actuator without ``<arm:motor>`` is an ideal motor: torque constant `IDEAL_TORQUE_CONSTANT` and every other
attribute at its default (no rotor inertia, no friction, no current limit).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from arm_urdf.errors import UrdfError
from arm_urdf.values import number

NAMESPACE = "urn:arm-stack:urdf:1"
ELEMENTS = ("motor", "elastic")
IDEAL_TORQUE_CONSTANT = 1.0   # N·m/A: the current reads as the motor torque


@dataclass(frozen=True)
class Field:
    """One attribute of ``<arm:ELEMENT>``: its unit, default (None: required) and range."""
    element: str
    attribute: str
    unit: str
    default: float | None
    low: float
    high: float
    low_open: bool
    meaning: str

    @property
    def required(self) -> bool:
        return self.default is None


FIELDS = (
    Field("motor", "torque_constant", "N·m/A", None, 0.0, 1e3, True,
          "motor torque per ampere, before the reduction"),
    Field("motor", "resistance", "Ω", 1.0, 0.0, 1e4, True, "armature resistance (the drive's electrical modes)"),
    Field("motor", "inductance", "H", 2e-3, 0.0, 10.0, True, "armature inductance (the drive's electrical modes)"),
    Field("motor", "rotor_inertia", "kg·m²", 0.0, 0.0, 10.0, False, "rotor inertia about its axis, motor side"),
    Field("motor", "viscous_friction", "N·m·s/rad", 0.0, 0.0, 1e3, False, "rotor viscous friction, motor side"),
    Field("motor", "current_limit", "A", math.inf, 0.0, math.inf, True, "the drive's current limit (inf: none)"),
    Field("elastic", "stiffness", "N·m/rad (N/m prismatic)", None, 0.0, 1e12, True,
          "series spring between rotor and link, link side"),
    Field("elastic", "damping", "N·m·s/rad (N·s/m prismatic)", 0.0, 0.0, 1e9, False,
          "damping across the spring, link side"),
)


def fields_of(element: str) -> tuple[Field, ...]:
    return tuple(f for f in FIELDS if f.element == element)


def validate(element: str, attributes: dict, path, where: str) -> dict[str, float]:
    """Every attribute of ``<arm:ELEMENT>`` as a float, defaults filled in.

    `attributes` is the element's ``attrib``; `where` names it in an error (e.g. ``actuator 'm1' <arm:motor>``).
    """
    known = {f.attribute: f for f in fields_of(element)}
    for name in attributes:
        if name not in known:
            raise UrdfError(path, f"{where} {name}", "unknown attribute", ", ".join(known))
    values = {}
    for name, field in known.items():
        if name not in attributes:
            if field.required:
                raise UrdfError(path, f"{where} {name}", "missing", f"{name} in {field.unit}")
            values[name] = field.default
            continue
        values[name] = number(attributes[name], path, f"{where} {name}", low=field.low, high=field.high,
                              low_open=field.low_open, finite=math.isfinite(field.high))
    return values


def markdown_table() -> str:
    """The namespace's reference: one row per attribute, from `FIELDS`."""
    rows = ["| element | attribute | unit | default | min | max | required | meaning |",
            "|---|---|---|---|---|---|---|---|"]
    for f in FIELDS:
        default = "—" if f.required else f"{f.default:g}"
        low = f"> {f.low:g}" if f.low_open else f"{f.low:g}"
        rows.append(f"| `arm:{f.element}` | `{f.attribute}` | {f.unit} | {default} | {low} | {f.high:g} | "
                    f"{'yes' if f.required else 'no'} | {f.meaning} |")
    return "\n".join(rows) + "\n"
