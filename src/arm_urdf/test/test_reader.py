"""The URDF as read: joints, links and visuals, our namespace where it may and may not be, and every refusal as
its one line (the transmissions' own: test_transmissions.py)."""
import pytest

from arm_urdf import description as d
from arm_urdf import reader
from arm_urdf.description import UrdfError, load, parse
from urdf_samples import MIXED, URDF_DIR, joint, links, one_joint, robot, transmission


def refusal(text, **kwargs) -> str:
    with pytest.raises(UrdfError) as caught:
        parse(text, path="arm.urdf", **kwargs)
    message = str(caught.value)
    assert "\n" not in message and message.startswith("arm.urdf: ")
    return message


# --- what is read ----------------------------------------------------------------------------------------------

def test_the_joints_in_file_order_with_their_fields():
    desc = parse(MIXED, path="mixed.urdf")
    assert desc.name == "mixed" and str(desc.path) == "mixed.urdf"
    assert [(j.name, j.type, j.parent, j.child) for j in desc.joints] == [
        ("j1", "revolute", "base", "l1"), ("j2", "revolute", "l1", "l2"), ("j3", "prismatic", "l2", "l3"),
        ("j4", "continuous", "l3", "l4"), ("tool_joint", "fixed", "l4", "tool")]
    j2, j4 = desc.joint("j2"), desc.joint("j4")
    assert j2.origin == d.Origin((0.0, 0.0, 0.3), (0.0, 0.0, 0.0)) and j2.axis == (0.0, 1.0, 0.0)
    assert j2.limit == d.Limit(-1.5, 1.5, 2.0, 30.0) and j2.damping == 0.1 and j2.friction == 0.0
    assert j4.axis == pytest.approx((0.0, 0.6, 0.8), abs=1e-15) and j4.origin.rpy == (0.3, -0.2, 0.1)
    assert j4.limit == d.Limit(None, None, 4.0, 5.0)
    assert [j.name for j in desc.moving_joints] == ["j1", "j2", "j3", "j4"]
    assert desc.joint("tool_joint").moving is False and j2.moving is True


def test_defaults_of_a_bare_joint():
    desc = parse(robot(links("a", "b") + '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
                       '</joint>'))
    j = desc.joint("j")
    assert j.axis == (1.0, 0.0, 0.0) and j.origin == d.Origin() and j.limit == d.Limit()
    assert (j.damping, j.friction, j.mimic) == (0.0, 0.0, None)
    assert desc.actuators == () and desc.path is None


def test_an_axis_is_made_a_unit_vector_and_friction_and_mimic_are_read():
    desc = parse(robot(links("a", "b", "c") + joint("j", "a", "b") + joint(
        "k", "b", "c", extra='<dynamics damping="0.5" friction="0.25"/><mimic joint="j" multiplier="1"/>')
        .replace('<axis xyz="0 1 0"/>', '<axis xyz="0 0 -2"/>', 1)))
    k = desc.joint("k")
    assert k.axis == (0.0, 0.0, -1.0) and (k.damping, k.friction, k.mimic) == (0.5, 0.25, "j")


def test_a_continuous_joint_has_no_position_limits_whatever_its_limit_says():
    desc = parse(robot(links("a", "b") + '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
                       '<limit lower="-1" upper="1" velocity="2" effort="3"/></joint>'))
    assert desc.joint("j").limit == d.Limit(None, None, 2.0, 3.0)


def test_links_with_their_inertia_and_visuals():
    text = robot('<material name="red"><color rgba="1 0 0 1"/></material>'
                 '<link name="a"><inertial><origin xyz="0 0 0.1" rpy="0 0.5 0"/><mass value="2"/>'
                 '<inertia ixx="1" ixy="0.1" ixz="0.2" iyy="2" iyz="0.3" izz="3"/></inertial>'
                 '<visual><origin xyz="1 2 3"/><geometry><box size="0.1 0.2 0.3"/></geometry>'
                 '<material name="red"/></visual>'
                 '<visual><geometry><cylinder radius="0.05" length="0.4"/></geometry>'
                 '<material name="own"><color rgba="0 1 0 0.5"/></material></visual>'
                 '<visual><geometry><sphere radius="0.07"/></geometry><material name="unknown"/></visual>'
                 '<visual><geometry><sphere radius="0.07"/></geometry></visual></link>'
                 '<link name="b"/>' + joint("f", "a", "b", "fixed"))
    a, b = parse(text).links
    assert a.inertial == d.Inertial(d.Origin((0.0, 0.0, 0.1), (0.0, 0.5, 0.0)), 2.0, (1.0, 0.1, 0.2, 2.0, 0.3, 3.0))
    assert [v.geometry for v in a.visuals] == [d.Box((0.1, 0.2, 0.3)), d.Cylinder(0.05, 0.4), d.Sphere(0.07),
                                               d.Sphere(0.07)]
    assert [v.rgba for v in a.visuals] == [(1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 0.5), None, None]
    assert a.visuals[0].origin.xyz == (1.0, 2.0, 3.0) and a.visuals[1].origin == d.Origin()
    assert b.inertial is None and b.visuals == ()


def test_an_inertia_element_may_leave_entries_out_and_the_robot_its_name():
    desc = parse('<robot><link name="a"><inertial><mass value="1"/><inertia ixx="2"/></inertial></link></robot>')
    assert desc.links[0].inertial.inertia == (2.0, 0.0, 0.0, 0.0, 0.0, 0.0) and desc.name == ""
    assert parse('<robot><link name="a"><inertial><mass value="1"/></inertial></link></robot>').links[0] \
        .inertial.inertia == (0.0,) * 6


def test_meshes_resolve_relative_to_the_urdf_and_keep_their_uri_and_scale(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "a.stl").write_bytes(b"solid")
    text = robot('<link name="a"><visual><geometry><mesh filename="meshes/a.stl" scale="2 2 2"/></geometry></visual>'
                 '<visual><geometry><mesh filename="meshes/a.stl"/></geometry></visual></link>')
    (tmp_path / "r.urdf").write_text(text)
    first, second = load(tmp_path / "r.urdf").links[0].visuals
    assert first.geometry == d.Mesh(str(tmp_path / "meshes" / "a.stl"), "meshes/a.stl", (2.0, 2.0, 2.0))
    assert second.geometry.scale == (1.0, 1.0, 1.0)
    unchecked = parse(text, check_meshes=False).links[0].visuals[0].geometry
    assert unchecked.filename == "meshes/a.stl"


def test_a_package_mesh_is_found_under_the_roots_given(tmp_path):
    (tmp_path / "pkg" / "m").mkdir(parents=True)
    (tmp_path / "pkg" / "m" / "x.dae").write_text("")
    text = robot('<link name="a"><visual><geometry><mesh filename="package://pkg/m/x.dae"/></geometry></visual></link>')
    mesh = parse(text, package_roots=[tmp_path]).links[0].visuals[0].geometry
    assert mesh.filename == str(tmp_path / "pkg" / "m" / "x.dae")
    assert "mesh 'package://pkg/m/x.dae' not found" in refusal(text, package_roots=[tmp_path / "elsewhere"])


def test_the_repository_urdfs_read():
    flex2 = load(URDF_DIR / "flex2.urdf")
    assert [a.name for a in flex2.actuators] == ["motor1", "motor2"]
    assert all(a.elastic == d.Elastic(450.0, 510.0) for a in flex2.actuators)
    assert [a.reduction for a in load(URDF_DIR / "flex1.urdf").actuators] == [100.0]
    assert [a.joint for a in load(URDF_DIR / "rrr.urdf").actuators] == ["joint1", "joint2", "joint3"]


# --- refusals --------------------------------------------------------------------------------------------------

def test_not_xml_names_the_line():
    assert refusal("<robot>\n<link name='a'>\n</robot>") == \
        "arm.urdf: line 3, column 2: not well-formed XML (allowed: a URDF: XML with a <robot> root)"


def test_a_root_other_than_robot():
    assert refusal("<sdf/>") == \
        "arm.urdf: <sdf>: the root element is not <robot> (allowed: a URDF: XML with a <robot> root)"


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_a_moving_base_is_refused(kind):
    assert refusal(robot(links("a", "b") + joint("j", "a", "b", kind))) == \
        (f"arm.urdf: joint 'j' type: '{kind}': fixed base only (allowed: revolute, continuous, prismatic, fixed)")


def test_an_unknown_joint_type():
    assert "joint 'j' type: 'screw' is not a joint type (allowed: revolute, continuous, prismatic, fixed)" in \
        refusal(robot(links("a", "b") + joint("j", "a", "b", "screw")))
    assert "joint 'j' type: None is not a joint type" in refusal(robot(links("a", "b") + joint("j", "a", "b", "x")
                                                                       .replace(' type="x"', "")))


def test_a_missing_mesh_file(tmp_path):
    text = robot('<link name="a"><visual><geometry><mesh filename="nowhere.stl"/></geometry></visual></link>')
    assert refusal(text) == ("arm.urdf: link 'a' <visual 0> <mesh> filename: mesh 'nowhere.stl' not found (looked at 1 "
                             "places) (allowed: package://PKG/PATH found under a package root or AMENT_PREFIX_PATH, "
                             "file://PATH, or a path relative to the URDF)")
    assert refusal(robot('<link name="a"><visual><geometry><mesh/></geometry></visual></link>')) == \
        "arm.urdf: link 'a' <visual 0> <mesh> filename: missing (allowed: a mesh file's package://, file:// or path)"


def test_visual_geometry_must_be_one_known_shape():
    assert "link 'a' <visual 0> <geometry>: 0 shapes (allowed: one of box, cylinder, sphere, mesh)" in \
        refusal(robot('<link name="a"><visual><geometry/></visual></link>'))
    assert "<visual 0> <geometry>: 0 shapes" in refusal(robot('<link name="a"><visual/></link>'))
    assert "<visual 1> <geometry>: 2 shapes" in refusal(robot(
        '<link name="a"><visual><geometry><sphere radius="1"/></geometry></visual>'
        '<visual><geometry><sphere radius="1"/><box size="1 1 1"/></geometry></visual></link>'))
    assert "link 'a' <visual 0> <capsule>: unknown shape (allowed: box, cylinder, sphere, mesh)" in \
        refusal(robot('<link name="a"><visual><geometry><capsule radius="1"/></geometry></visual></link>'))


@pytest.mark.parametrize("shape, field", [
    ('<box size="1 -1 1"/>', "<box> size: '-1' is out of range"), ('<box size="1 1"/>', "<box> size: '1 1' has 2"),
    ('<cylinder radius="-1" length="1"/>', "link 'a' <visual 0> <cylinder> radius: '-1' is out of range"),
    ('<cylinder radius="1"/>', "<cylinder> length: missing"),
    ('<sphere radius="x"/>', "<sphere> radius: 'x' is not a number"),
    ('<mesh filename="a.stl" scale="1 1"/>', "link 'a' <visual 0> <mesh> scale: '1 1' has 2 values"),
])
def test_malformed_shapes(shape, field):
    assert field in refusal(robot(f'<link name="a"><visual><geometry>{shape}</geometry></visual></link>'),
                            check_meshes=False)


def test_malformed_colours():
    assert "material 'm' <color rgba>: '1 0 0 2' is out of range (allowed: 4 numbers in [0, 1])" in \
        refusal(robot('<material name="m"><color rgba="1 0 0 2"/></material><link name="a"/>'))
    assert "link 'a' <visual 0> <material> <color rgba>: '1 0 0' has 3 values" in refusal(robot(
        '<link name="a"><visual><geometry><sphere radius="1"/></geometry><material><color rgba="1 0 0"/></material>'
        '</visual></link>'))
    # a named material without a colour (a texture) is simply not a colour
    textured = parse(robot('<material name="t"><texture filename="x.png"/></material><link name="a"/>'))
    assert textured.links[0].name == "a"


def test_a_robot_is_one_tree():
    assert refusal(robot('<link name="a"/><link name="b"/>')) == (
        "arm.urdf: <robot>: 2 root links (a, b) (allowed: a tree of links and joints with one root link, the base)")
    assert "<robot>: 0 root links (no link)" in refusal("<robot/>")
    cycle = links("a", "b", "c", "d") + joint("j", "a", "b") + joint("k", "c", "d") + joint("l", "d", "c")
    assert refusal(robot(cycle)) == ("arm.urdf: link 'c': not connected to the base 'a' (allowed: a tree of links and "
                                     "joints with one root link, the base)")
    deep = links("a", "b", "c", "d") + joint("j", "a", "b") + joint("k", "b", "c") + joint("l", "a", "d")
    assert [j.name for j in parse(robot(deep)).joints] == ["j", "k", "l"]


def test_a_fixed_joint_has_no_axis_whatever_it_says():
    text = robot(links("a", "b") + '<joint name="f" type="fixed"><parent link="a"/><child link="b"/>'
                 '<axis xyz="0 0 0"/></joint>')
    assert parse(text).joint("f").axis == (1.0, 0.0, 0.0)


@pytest.mark.parametrize("body, message", [
    ('<link name="a"/><link name="a"/>', "link 'a': duplicate name (allowed: one link per name)"),
    (links("a", "b", "c") + joint("j", "a", "b") + joint("j", "b", "c"), "joint 'j': duplicate name"),
    ('<link/>', "<link> name: missing (allowed: a name on every <link>)"),
    (links("a", "b") + '<joint type="fixed"><parent link="a"/><child link="b"/></joint>', "<joint> name: missing"),
    (links("a") + joint("j", "a", "zz"), "joint 'j' <child link>: no link 'zz' (allowed: the name of a <link>"),
    (links("b") + joint("j", "zz", "b"), "joint 'j' <parent link>: no link 'zz'"),
    (links("a", "b") + '<joint name="j" type="fixed"><child link="b"/></joint>',
     "joint 'j' <parent link>: missing (allowed: the name of a <link> of the file)"),
    (links("a", "b") + '<joint name="j" type="fixed"><parent link="a"/><child/></joint>',
     "joint 'j' <child link>: missing"),
    (links("a", "b", "c") + joint("j", "a", "c") + joint("k", "b", "c"),
     "joint 'k' <child link>: link 'c' has two parents (allowed: a tree"),
])
def test_structural_refusals(body, message):
    assert message in refusal(robot(body))


@pytest.mark.parametrize("extra, message", [
    ('<limit lower="x" upper="1"/>', "joint 'j' <limit lower>: 'x' is not a number (allowed: a finite number)"),
    ('<limit lower="1" upper="0"/>', "joint 'j' <limit lower upper>: lower 1 > upper 0 (allowed: lower <= upper)"),
    ('<limit velocity="-1"/>', "joint 'j' <limit velocity>: '-1' is out of range (allowed: a finite number >= 0)"),
    ('<limit effort="-1"/>', "joint 'j' <limit effort>: '-1' is out of range"),
    ('<dynamics damping="-0.1"/>', "joint 'j' <dynamics damping>: '-0.1' is out of range"),
    ('<dynamics friction="a"/>', "joint 'j' <dynamics friction>: 'a' is not a number"),
    ('<origin xyz="0 0"/>', "joint 'j' <origin xyz>: '0 0' has 2 values"),
    ('<origin rpy="0 0 x"/>', "joint 'j' <origin rpy>: 'x' is not a number"),
    ('<axis xyz="0 0 0"/>', "joint 'j' <axis xyz>: the zero vector (allowed: a non-zero direction)"),
    ('<axis xyz="1 0"/>', "joint 'j' <axis xyz>: '1 0' has 2 values"),
])
def test_malformed_joint_values(extra, message):
    assert message in refusal(robot(links("a", "b") + f'<joint name="j" type="continuous"><parent link="a"/>'
                                                      f'<child link="b"/>{extra}</joint>'))


def test_a_limit_of_equal_bounds_and_zero_rates_is_accepted():
    text = robot(links("a", "b") + '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                 '<limit lower="0.5" upper="0.5" velocity="0" effort="0"/></joint>')
    assert parse(text).joint("j").limit == d.Limit(0.5, 0.5, 0.0, 0.0)


@pytest.mark.parametrize("inertial, message", [
    ('<mass value="-1"/>', "link 'a' <mass value>: '-1' is out of range"),
    ('<inertia ixx="1"/>', "link 'a' <mass value>: missing"),
    ('<mass value="1"/><inertia ixx="a"/>', "link 'a' <inertia ixx>: 'a' is not a number"),
    ('<mass value="1"/><origin xyz="1"/>', "link 'a' <origin xyz>"),
])
def test_malformed_inertia(inertial, message):
    assert message in refusal(robot(f'<link name="a"><inertial>{inertial}</inertial></link>'))


def test_two_transmissions_may_not_name_one_actuator():
    assert "actuator 'm': duplicate name (allowed: one actuator per name)" in refusal(robot(
        links("a", "b", "c") + joint("j", "a", "b") + joint("k", "b", "c") + transmission("j", "m") +
        transmission("k", "m")))


@pytest.mark.parametrize("inside, message", [
    ('<arm:motor torque_constant="1" rotorinertia="1"/>', "<arm:motor> rotorinertia: unknown attribute"),
    ('<arm:gear ratio="3"/>', "<arm:gear>: unknown element of our namespace (allowed: <arm:motor>, <arm:elastic>)"),
    ('<arm:motor torque_constant="1"><arm:x/></arm:motor>', "<arm:motor> <arm:x>: unknown element (allowed: "
                                                            "attributes only, no child elements)"),
    ('<arm:motor torque_constant="1"><note/></arm:motor>', "<arm:motor> <note>: unknown element (allowed: attributes "
                                                           "only, no child elements)"),
])
def test_our_namespace_refuses_what_it_does_not_define(inside, message):
    assert message in refusal(one_joint(inside))


def test_our_namespace_outside_an_actuator():
    assert "<arm:motor> in <joint>: misplaced (allowed: <arm:motor> inside an <actuator> of a <transmission>)" in \
        refusal(robot(links("a", "b") + joint("j", "a", "b", extra='<arm:motor torque_constant="1"/>')))
    assert refusal(robot(links("a", "b") + joint("j", "a", "b").replace("<joint ", '<joint arm:gain="2" '))) == \
        ("arm.urdf: <joint> attribute arm:gain: unknown attribute of our namespace (allowed: arm:motor and "
         "arm:elastic elements only)")
    assert "<arm:motor> attribute arm:torque_constant: unknown attribute" in refusal(one_joint(
        '<arm:motor arm:torque_constant="1"/>'))


def test_other_namespaces_are_left_alone():
    text = one_joint('<drake:gear_ratio xmlns:drake="http://drake.mit.edu" value="100"/>')
    assert parse(text).actuators[0].motor == d.ideal_motor()


def test_every_part_of_a_description_is_immutable_and_the_defaults_are_empty():
    for cls in (d.Origin, d.Limit, d.Joint, d.Inertial, d.Box, d.Cylinder, d.Sphere, d.Mesh, d.Visual, d.Link, d.Motor,
                d.Elastic, d.Actuator, d.Description, reader._Context):
        assert cls.__dataclass_params__.frozen, cls.__name__
    assert d.Origin() == d.Origin((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert d.Limit() == d.Limit(None, None, None, None)
