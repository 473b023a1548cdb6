"""The description's transformations (locked joints, default motors, overrides, a payload), the limits a caller
needs, the file's loading, and the rigid body handed to Pinocchio."""
import math
import xml.etree.ElementTree as ET

import pytest

from arm_urdf import description as d
from arm_urdf.description import UrdfError, load, parse
from urdf_samples import MIXED, joint, links, robot, transmission


# --- transformations -------------------------------------------------------------------------------------------

def test_locked_joints_become_fixed_and_lose_their_actuators():
    desc = parse(MIXED).locked(["j2", "j3"])
    assert [j.name for j in desc.moving_joints] == ["j1", "j4"]
    assert desc.joint("j2").type == "fixed" and desc.joint("j2").origin.xyz == (0.0, 0.0, 0.3)
    assert [a.name for a in desc.actuators] == ["m1", "m4"]
    mimic = parse(robot(links("a", "b") + joint("j", "a", "b", extra='<mimic joint="x"/>'))).locked(["j"])
    assert mimic.joint("j").mimic is None
    with pytest.raises(UrdfError, match=r"lock 'nope': no such joint \(allowed: j1, j2, j3, j4, tool_joint\)"):
        parse(MIXED).locked(["nope"])
    with pytest.raises(UrdfError, match=r"lock 'j': no such joint \(allowed: none\)$"):
        parse(robot('<link name="a"/>')).locked(["j"])


def test_default_actuators_go_to_every_moving_joint_without_one():
    desc = parse(MIXED).with_default_actuators(20.0)
    added = [a for a in desc.actuators if a.transmission == ""]
    assert [(a.name, a.joint, a.reduction) for a in added] == [("j3_motor", "j3", 20.0)]
    assert added[0].motor == d.ideal_motor() and added[0].elastic is None
    assert len(desc.actuators) == 4
    assert parse(MIXED).with_default_actuators(None) == parse(MIXED)
    with pytest.raises(UrdfError, match=r"^<string>: default_reduction: 0 is out of range \(allowed: a finite number "
                                        r"> 0\)$"):
        parse(MIXED).with_default_actuators(0)
    assert parse(MIXED).with_default_actuators(0.5).actuator_of("j3").reduction == 0.5
    text = robot(links("a", "b", "c") + joint("j", "a", "b") + joint("k", "b", "c") + transmission("j", "k_motor"))
    with pytest.raises(UrdfError, match=r"default actuator 'k_motor': duplicate name \(allowed: actuator names that "
                                        r"differ from JOINT_motor\)$"):
        parse(text).with_default_actuators(2.0)


def test_overrides_replace_actuator_and_joint_values():
    desc = parse(MIXED).with_overrides({"m2.stiffness": 480, "m2.damping": 1.5, "m1.reduction": 40,
                                        "m1.rotor_inertia": 3e-5, "j3.damping": 0.0, "m4.current_limit": "inf"})
    m1, m2, m4 = desc.actuators
    assert m2.elastic == d.Elastic(480.0, 1.5) and m1.reduction == 40.0 and m1.motor.rotor_inertia == 3e-5
    assert desc.joint("j3").damping == 0.0 and m4.motor.current_limit == math.inf
    assert desc.joint("j1").damping == 0.2 and m4.elastic == d.Elastic(50.0, 0.1)
    assert parse(MIXED).with_overrides(None) == parse(MIXED)
    assert parse(MIXED).with_overrides({"m1.reduction": 0.5}).actuators[0].reduction == 0.5


@pytest.mark.parametrize("key, value, message", [
    ("m1.stiffness", 10, "override 'm1.stiffness': actuator 'm1' is rigid: it has no spring (allowed: an actuator "
                         "with <arm:elastic>)"),
    ("m1.colour", 1, "override 'm1.colour': 'colour' is not an actuator attribute (allowed: reduction, "
                     "torque_constant, resistance, inductance, rotor_inertia, viscous_friction, current_limit, "
                     "stiffness, damping)"),
    ("j1.stiffness", 1, "override 'j1.stiffness': names no actuator attribute or joint damping (allowed: "
                        "ACTUATOR.reduction, ACTUATOR.<schema attribute>, JOINT.damping)"),
    ("x.damping", 1, "override 'x.damping': names no actuator attribute or joint damping"),
    ("m2.rotor_inertia", 0, "override 'm2.rotor_inertia': an elastic actuator needs the rotor's inertia "
                            "(allowed: > 0)"),
    ("m2.stiffness", -1, "m2.stiffness: -1 is out of range"),
    ("m1.reduction", 0, "m1.reduction: 0 is out of range"),
    ("j1.damping", -1, "j1.damping: -1 is out of range"),
])
def test_overrides_refuse_what_they_cannot_change(key, value, message):
    with pytest.raises(UrdfError) as caught:
        parse(MIXED, path="arm.urdf").with_overrides({key: value})
    assert str(caught.value).startswith(f"arm.urdf: {message}")


def test_a_payload_is_a_fixed_point_mass():
    desc = parse(MIXED).with_payload("tool", 1.5, (0.0, 0.0, 0.2))
    link, fixed = desc.links[-1], desc.joints[-1]
    assert link == d.Link("payload", d.Inertial(d.Origin(), 1.5, (0.0,) * 6), ())
    assert fixed == d.Joint("payload", "fixed", "tool", "payload", d.Origin((0.0, 0.0, 0.2)), (1.0, 0.0, 0.0),
                            d.Limit(), 0.0, 0.0, None)
    light = parse(MIXED).with_payload("l2", 0.5, name="box")
    assert light.links[-1].name == "box" and light.links[-1].inertial.mass == 0.5
    assert light.joints[-1].origin == d.Origin((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(UrdfError, match=r"payload link 'nope': no such link \(allowed: base, l1, l2, l3, l4, tool\)$"):
        parse(MIXED).with_payload("nope", 1.0)
    with pytest.raises(UrdfError, match=r"payload name 'l1': duplicate name \(allowed: a name no link or joint has\)$"):
        parse(MIXED).with_payload("tool", 1.0, name="l1")
    with pytest.raises(UrdfError, match=r"payload name 'j1': duplicate name"):
        parse(MIXED).with_payload("tool", 1.0, name="j1")
    with pytest.raises(UrdfError, match=r"^<string>: payload mass: -1.0 is out of range \(allowed: a finite number "
                                        r">= 0\)$"):
        parse(MIXED).with_payload("tool", -1.0)


def test_require_limits_names_the_first_joint_lacking_them():
    desc = parse(MIXED, path="arm.urdf")
    desc.require_limits(["j1", "j2", "j3"])
    desc.require_limits(fields=("velocity", "effort"))
    with pytest.raises(UrdfError) as caught:
        desc.require_limits()
    assert str(caught.value) == ("arm.urdf: joint 'j4' <limit lower>: missing, and needed here (allowed: "
                                 "<limit lower=... upper=.../> on the joint)")
    bare = parse(robot(links("a", "b") + '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                       '<limit lower="0" upper="1"/></joint>'))
    with pytest.raises(UrdfError, match=r"joint 'j' <limit velocity>: missing, and needed here \(allowed: "
                                        r"<limit velocity=... effort=.../> on the joint\)$"):
        bare.require_limits(["j"], ("velocity", "effort"))
    bare.require_limits(["j"])


# --- the rigid body for Pinocchio ------------------------------------------------------------------------------

def test_the_rigid_body_xml_is_the_links_and_joints_after_the_changes():
    """Pinocchio models what the description holds once changed: a locked joint is fixed there too."""
    from arm_urdf.rigid_body import rigid_body_xml
    desc = parse(MIXED).locked(["j3"])
    assert desc.rigid_body_xml() == rigid_body_xml("mixed", desc.links, desc.joints)
    assert ET.fromstring(desc.rigid_body_xml()).find("joint[@name='j3']").get("type") == "fixed"


def test_an_unreadable_file(tmp_path):
    with pytest.raises(UrdfError) as caught:
        load(tmp_path / "none.urdf")
    assert str(caught.value) == (f"{tmp_path / 'none.urdf'}: file: cannot be read (No such file or directory) "
                                 "(allowed: a readable URDF file)")


def test_load_reads_utf8_and_checks_meshes_by_default(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text(robot('<!-- rotor: 3.4e-6 kg·m², θ̇ -->' + links("a")), encoding="utf-8")
    assert load(path).path == path and load(path).links[0].name == "a"
    missing = robot('<link name="a"><visual><geometry><mesh filename="none.stl"/></geometry></visual></link>')
    path.write_text(missing, encoding="utf-8")
    with pytest.raises(UrdfError, match="mesh 'none.stl' not found"):
        load(path)
    with pytest.raises(UrdfError, match="mesh 'none.stl' not found"):
        parse(missing)
    assert load(path, check_meshes=False).links[0].visuals[0].geometry.uri == "none.stl"
    assert parse(missing, path=path, check_meshes=False).path == path


def test_a_description_is_immutable():
    assert d.Description.__dataclass_params__.frozen
