"""The rigid body alone, as a URDF for Pinocchio: the links' inertia and the joints, every float written exactly
(repr). Continuous joints become revolute without bounds: one angle, not Pinocchio's (cos, sin)."""
from __future__ import annotations

import xml.etree.ElementTree as ET

from arm_urdf.parts import Joint, Link, Origin


def rigid_body_xml(name: str, links: tuple[Link, ...], joints: tuple[Joint, ...]) -> str:
    robot = ET.Element("robot", name=name)
    for link in links:
        _link_xml(robot, link)
    for joint in joints:
        _joint_xml(robot, joint)
    return ET.tostring(robot, encoding="unicode")


def _origin_xml(parent: ET.Element, origin: Origin) -> None:
    ET.SubElement(parent, "origin", xyz=_floats(origin.xyz), rpy=_floats(origin.rpy))


def _link_xml(robot: ET.Element, link: Link) -> None:
    element = ET.SubElement(robot, "link", name=link.name)
    if link.inertial is None:
        return
    inertial = ET.SubElement(element, "inertial")
    _origin_xml(inertial, link.inertial.origin)
    ET.SubElement(inertial, "mass", value=repr(link.inertial.mass))
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    ET.SubElement(inertial, "inertia", {k: repr(v) for k, v in zip(keys, link.inertial.inertia)})


def _joint_xml(robot: ET.Element, joint: Joint) -> None:
    kind = "revolute" if joint.type == "continuous" else joint.type
    element = ET.SubElement(robot, "joint", name=joint.name, type=kind)
    ET.SubElement(element, "parent", link=joint.parent)
    ET.SubElement(element, "child", link=joint.child)
    _origin_xml(element, joint.origin)
    if kind == "fixed":
        return
    ET.SubElement(element, "axis", xyz=_floats(joint.axis))
    lower = -1e300 if joint.limit.lower is None else joint.limit.lower
    upper = 1e300 if joint.limit.upper is None else joint.limit.upper
    ET.SubElement(element, "limit", lower=repr(lower), upper=repr(upper),
                  velocity=repr(joint.limit.velocity or 0.0), effort=repr(joint.limit.effort or 0.0))


def _floats(values) -> str:
    return " ".join(repr(float(v)) for v in values)
