"""Our namespace's one table, its validation against it, and its rendering for the docs."""
import dataclasses
import math

import pytest

from arm_urdf import schema
from arm_urdf.errors import UrdfError


def test_the_namespace_and_its_elements():
    assert schema.NAMESPACE == "urn:arm-stack:urdf:1"
    assert schema.ELEMENTS == ("motor", "elastic")
    assert schema.IDEAL_TORQUE_CONSTANT == 1.0


def test_the_table_holds_every_attribute_with_its_unit_default_and_range():
    rows = {(f.element, f.attribute): (f.unit, f.default, f.low, f.high, f.low_open, f.required) for f in schema.FIELDS}
    assert rows == {
        ("motor", "torque_constant"): ("N·m/A", None, 0.0, 1e3, True, True),
        ("motor", "resistance"): ("Ω", 1.0, 0.0, 1e4, True, False),
        ("motor", "inductance"): ("H", 2e-3, 0.0, 10.0, True, False),
        ("motor", "rotor_inertia"): ("kg·m²", 0.0, 0.0, 10.0, False, False),
        ("motor", "viscous_friction"): ("N·m·s/rad", 0.0, 0.0, 1e3, False, False),
        ("motor", "current_limit"): ("A", math.inf, 0.0, math.inf, True, False),
        ("elastic", "stiffness"): ("N·m/rad (N/m prismatic)", None, 0.0, 1e12, True, True),
        ("elastic", "damping"): ("N·m·s/rad (N·s/m prismatic)", 0.0, 0.0, 1e9, False, False),
    }
    assert [f.attribute for f in schema.fields_of("elastic")] == ["stiffness", "damping"]
    assert [f.meaning for f in schema.FIELDS] == [
        "motor torque per ampere, before the reduction", "armature resistance (the drive's electrical modes)",
        "armature inductance (the drive's electrical modes)", "rotor inertia about its axis, motor side",
        "rotor viscous friction, motor side", "the drive's current limit (inf: none)",
        "series spring between rotor and link, link side", "damping across the spring, link side"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        schema.FIELDS[0].default = 2.0


def test_validate_fills_the_defaults_and_reads_the_given_values():
    values = schema.validate("motor", {"torque_constant": "0.05", "current_limit": "12"}, "a.urdf", "actuator 'm'")
    assert values == {"torque_constant": 0.05, "resistance": 1.0, "inductance": 2e-3, "rotor_inertia": 0.0,
                      "viscous_friction": 0.0, "current_limit": 12.0}
    assert schema.validate("motor", {"torque_constant": "1", "current_limit": "inf"}, None, "m")["current_limit"] \
        == math.inf
    assert schema.validate("elastic", {"stiffness": "300"}, None, "e") == {"stiffness": 300.0, "damping": 0.0}


def test_validate_refuses_an_unknown_attribute_naming_the_known_ones():
    with pytest.raises(UrdfError) as caught:
        schema.validate("motor", {"torque_constant": "1", "kt": "1"}, "a.urdf", "actuator 'm' <arm:motor>")
    assert str(caught.value) == ("a.urdf: actuator 'm' <arm:motor> kt: unknown attribute (allowed: torque_constant, "
                                 "resistance, inductance, rotor_inertia, viscous_friction, current_limit)")
    assert caught.value.path == "a.urdf" and caught.value.field == "actuator 'm' <arm:motor> kt"


def test_validate_refuses_a_missing_required_attribute():
    with pytest.raises(UrdfError) as caught:
        schema.validate("elastic", {"damping": "1"}, "a.urdf", "e")
    assert str(caught.value) == "a.urdf: e stiffness: missing (allowed: stiffness in N·m/rad (N/m prismatic))"


@pytest.mark.parametrize("element, attribute, value", [
    ("motor", "torque_constant", "0"), ("motor", "torque_constant", "1001"), ("motor", "rotor_inertia", "-1e-9"),
    ("motor", "rotor_inertia", "10.5"), ("motor", "current_limit", "0"), ("motor", "resistance", "nan"),
    ("elastic", "stiffness", "inf"), ("elastic", "damping", "-0.1"), ("motor", "inductance", "0"),
])
def test_validate_refuses_values_outside_the_table(element, attribute, value):
    attributes = {"torque_constant": "1"} if element == "motor" else {"stiffness": "1"}
    attributes[attribute] = value
    with pytest.raises(UrdfError, match=f"{attribute}: '{value}' is out of range"):
        schema.validate(element, attributes, None, "x")


def test_the_edges_of_the_ranges_are_accepted():
    motor = schema.validate("motor", {"torque_constant": "1000", "rotor_inertia": "0", "viscous_friction": "1000",
                                      "resistance": "1e4", "inductance": "10"}, None, "m")
    assert (motor["torque_constant"], motor["rotor_inertia"], motor["viscous_friction"]) == (1000.0, 0.0, 1000.0)
    assert schema.validate("elastic", {"stiffness": "1e12", "damping": "1e9"}, None, "e") == \
        {"stiffness": 1e12, "damping": 1e9}


def test_the_markdown_table_is_rendered_from_the_fields():
    table = schema.markdown_table()
    lines = table.splitlines()
    assert lines[0] == "| element | attribute | unit | default | min | max | required | meaning |"
    assert lines[1] == "|---|---|---|---|---|---|---|---|"
    assert len(lines) == 2 + len(schema.FIELDS) and table.endswith("\n")
    assert lines[2] == ("| `arm:motor` | `torque_constant` | N·m/A | — | > 0 | 1000 | yes | motor torque per ampere, "
                        "before the reduction |")
    assert lines[5] == ("| `arm:motor` | `rotor_inertia` | kg·m² | 0 | 0 | 10 | no | rotor inertia about its axis, "
                        "motor side |")
    assert "| `arm:motor` | `current_limit` | A | inf | > 0 | inf | no |" in lines[7]
    assert lines[9].startswith("| `arm:elastic` | `damping` | N·m·s/rad (N·s/m prismatic) | 0 | 0 | 1e+09 | no |")


def test_the_packages_readme_holds_the_table_as_rendered():
    from pathlib import Path
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    assert schema.markdown_table() in readme


def test_the_users_guide_holds_the_table_as_rendered():
    from pathlib import Path
    guide = Path(__file__).resolve().parents[3] / "docs" / "urdf.md"
    if not guide.is_file():
        pytest.skip("no docs/ in this copy of the repository (the mutation runner's copies src/ and tests/)")
    guide = guide.read_text(encoding="utf-8")
    assert schema.markdown_table() in guide
