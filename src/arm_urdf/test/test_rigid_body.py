"""arm_urdf.rigid_body: the links and joints alone as the URDF Pinocchio reads, every float exact; Pinocchio's
model of it checked against a pendulum's equations."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from arm_urdf.description import parse
from arm_urdf.parts import Inertial, Joint, Limit, Link, Origin
from arm_urdf.rigid_body import rigid_body_xml
from urdf_samples import MIXED, links, robot

pin = pytest.importorskip("pinocchio")


def pendulum(kind="revolute", mass=2.0, arm=0.3, inertia=(0.01, 0.0, 0.0, 0.02, 0.0, 0.03), limit=Limit(),
             origin=Origin()):
    """base -j (about y)- bob: the bob's centre of mass `arm` along x of the joint frame."""
    bob = Link("bob", Inertial(Origin((arm, 0.0, 0.0)), mass, inertia), ())
    j = Joint("j", kind, "base", "bob", origin, (0.0, 1.0, 0.0), limit, 0.0, 0.0, None)
    return rigid_body_xml("pendulum", (Link("base", None, ()), bob), (j,))


def test_the_rigid_body_xml_holds_the_links_and_joints_exactly():
    root = ET.fromstring(parse(MIXED).rigid_body_xml())
    assert root.tag == "robot" and root.get("name") == "mixed"
    assert [e.tag for e in root] == ["link"] * 6 + ["joint"] * 5
    l1 = root.find("link[@name='l1']/inertial")
    assert l1.find("origin").attrib == {"xyz": "0.05 0.02 0.2", "rpy": "0.1 0.0 0.2"}
    assert l1.find("mass").get("value") == "2.0"
    assert l1.find("inertia").attrib == {"ixx": "0.03", "ixy": "0.002", "ixz": "-0.001", "iyy": "0.025",
                                         "iyz": "0.003", "izz": "0.01"}
    assert root.find("link[@name='base']").find("inertial") is None
    j4 = root.find("joint[@name='j4']")
    assert j4.get("type") == "revolute" and j4.find("axis").get("xyz") == "0.0 0.6 0.8"
    assert j4.find("limit").attrib == {"lower": "-1e+300", "upper": "1e+300", "velocity": "4.0", "effort": "5.0"}
    assert j4.find("origin").attrib == {"xyz": "0.1 0.0 0.0", "rpy": "0.3 -0.2 0.1"}
    assert (j4.find("parent").get("link"), j4.find("child").get("link")) == ("l3", "l4")
    j2 = root.find("joint[@name='j2']")
    assert j2.find("limit").attrib == {"lower": "-1.5", "upper": "1.5", "velocity": "2.0", "effort": "30.0"}
    tool = root.find("joint[@name='tool_joint']")
    assert tool.get("type") == "fixed" and tool.find("axis") is None and tool.find("limit") is None
    assert root.find("transmission") is None and root.find("ros2_control") is None


def test_a_joint_without_limit_values_gets_unbounded_ones_for_pinocchio():
    text = robot(links("a", "b") + '<joint name="j" type="prismatic"><parent link="a"/><child link="b"/></joint>')
    limit = ET.fromstring(parse(text).rigid_body_xml()).find("joint/limit")
    assert limit.attrib == {"lower": "-1e+300", "upper": "1e+300", "velocity": "0.0", "effort": "0.0"}


def test_pinocchio_reads_a_pendulum_whose_gravity_and_inertia_are_the_textbook_ones():
    """About y with the centre of mass at x = l: z = −l sin q, so V = −m g l sin q, g(q) = ∂V/∂q = −m g l cos q,
    and M = I_yy + m l² (the parallel-axis theorem)."""
    m, l, iyy = 2.0, 0.3, 0.02
    model = pin.buildModelFromXML(pendulum(mass=m, arm=l))
    data = model.createData()
    assert (model.nq, model.nv) == (1, 1)
    for q in (-1.0, 0.0, 0.4, 2.5):
        qs = np.array([q])
        assert pin.computeGeneralizedGravity(model, data, qs)[0] == pytest.approx(-m * 9.81 * l * math.cos(q),
                                                                                 rel=1e-12, abs=1e-12)
        assert pin.crba(model, data, qs)[0, 0] == pytest.approx(iyy + m * l ** 2, rel=1e-12)


def test_a_continuous_joint_is_one_angle_for_pinocchio_not_a_cosine_and_a_sine():
    text = pendulum("continuous", limit=Limit(None, None, 3.0, 4.0))
    joint = ET.fromstring(text).find("joint")
    assert joint.get("type") == "revolute"
    assert joint.find("limit").attrib == {"lower": "-1e+300", "upper": "1e+300", "velocity": "3.0", "effort": "4.0"}
    model = pin.buildModelFromXML(text)
    assert (model.nq, model.nv) == (1, 1)
    np.testing.assert_array_equal(model.velocityLimit, [3.0])
    np.testing.assert_array_equal(model.effortLimit, [4.0])


def test_a_prismatic_joint_carries_the_mass_alone():
    model = pin.buildModelFromXML(pendulum("prismatic", mass=1.5, limit=Limit(-0.1, 0.2, 0.5, 100.0)))
    data = model.createData()
    np.testing.assert_array_equal(model.lowerPositionLimit, [-0.1])
    np.testing.assert_array_equal(model.upperPositionLimit, [0.2])
    assert pin.crba(model, data, np.array([0.05]))[0, 0] == pytest.approx(1.5, rel=1e-14)
    assert pin.computeGeneralizedGravity(model, data, np.array([0.05]))[0] == pytest.approx(0.0, abs=1e-14)


def test_a_fixed_joint_adds_its_child_to_its_parent():
    bob = Link("bob", Inertial(Origin((0.0, 0.0, 0.5)), 3.0, (0.0,) * 6), ())
    weld = Joint("w", "fixed", "base", "bob", Origin((0.0, 0.0, 1.0)), (1.0, 0.0, 0.0), Limit(1.0, 2.0, 3.0, 4.0),
                 0.0, 0.0, None)
    text = rigid_body_xml("welded", (Link("base", None, ()), bob), (weld,))
    element = ET.fromstring(text).find("joint")
    assert element.get("type") == "fixed" and element.find("axis") is None and element.find("limit") is None
    assert element.find("origin").attrib == {"xyz": "0.0 0.0 1.0", "rpy": "0.0 0.0 0.0"}
    assert pin.buildModelFromXML(text).nq == 0


def test_every_float_reaches_pinocchio_exactly():
    """repr is the shortest text that reads back as the same double: 0.1 + 0.2 is not 0.3."""
    m = 0.1 + 0.2
    origin = Origin((0.1 + 0.7, 0.0, 0.0), (0.0, 0.0, 1 / 3))
    text = pendulum(mass=m, arm=1 / 7, origin=origin, limit=Limit(-2 / 3, 2 / 3, 1 / 9, 1e-17))
    model = pin.buildModelFromXML(text)
    assert model.inertias[1].mass == m and model.inertias[1].lever[0] == 1 / 7
    assert model.jointPlacements[1].translation[0] == 0.1 + 0.7
    assert model.lowerPositionLimit[0] == -2 / 3 and model.upperPositionLimit[0] == 2 / 3
    assert model.velocityLimit[0] == 1 / 9 and model.effortLimit[0] == 1e-17
    yaw = 1 / 3
    np.testing.assert_allclose(model.jointPlacements[1].rotation,
                               [[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0],
                                [0.0, 0.0, 1.0]], rtol=0, atol=1e-15)
    inertial = ET.fromstring(text).find("link[@name='bob']/inertial")
    assert inertial.find("mass").get("value") == "0.30000000000000004"
    assert inertial.find("origin").get("xyz") == "0.14285714285714285 0.0 0.0"


def test_the_links_come_first_then_the_joints_in_their_order():
    root = ET.fromstring(rigid_body_xml("empty", (), ()))
    assert root.tag == "robot" and root.get("name") == "empty" and list(root) == []
    text = pendulum()
    assert [(e.tag, e.get("name")) for e in ET.fromstring(text)] == [("link", "base"), ("link", "bob"),
                                                                     ("joint", "j")]
