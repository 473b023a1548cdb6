"""A URDF read with the standard library's ElementTree: the robot's name, its links (inertia, visuals) and
joints, and its actuators (`arm_urdf.transmissions`). Our namespace is allowed only where the schema puts it.

Fixed base only: a floating or planar joint is refused. A continuous joint has no position limits, whatever its
``<limit>`` says; a fixed joint has no axis, whatever its ``<axis>`` says. Everything wrong is one `UrdfError` line naming the file and the field.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from pathlib import Path

from arm_urdf import meshes, schema, transmissions
from arm_urdf.errors import UrdfError
from arm_urdf.parts import Box, Cylinder, Inertial, Joint, Limit, Link, Mesh, Origin, Sphere, Visual
from arm_urdf.values import number, vector

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
REFUSED_TYPES = ("floating", "planar")
OURS = transmissions.OURS
LIMIT_FIELDS = ("lower", "upper", "velocity", "effort")


def read(text: str, path: Path | None, package_roots, check_meshes: bool):
    """(name, joints, links, actuators) of the URDF `text`; `path` names it in errors and anchors relative mesh
    paths."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        line, column = error.position
        raise UrdfError(path, f"line {line}, column {column}", "not well-formed XML",
                        "a URDF: XML with a <robot> root") from None
    if root.tag != "robot":
        raise UrdfError(path, f"<{root.tag}>", "the root element is not <robot>", "a URDF: XML with a <robot> root")
    _check_namespace_use(root, path)
    context = _Context(path, package_roots, check_meshes, _materials(root, path))
    links = _unique(tuple(_link(e, context) for e in root.findall("link")), "link", path)
    joints = _unique(tuple(_joint(e, path) for e in root.findall("joint")), "joint", path)
    _check_tree(links, joints, path)
    actuators = _unique(transmissions.actuators(root, joints, path), "actuator", path)
    return root.get("name", ""), joints, links, actuators


# --- robot-wide checks -----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Context:
    path: Path | None
    package_roots: tuple
    check_meshes: bool
    materials: dict


def _check_namespace_use(root: ET.Element, path) -> None:
    """Our namespace only as ``<arm:motor>`` or ``<arm:elastic>`` directly inside an ``<actuator>``, with
    no attributes of ours anywhere else and no children."""
    for parent in root.iter():
        for name in parent.attrib:
            if name.startswith(OURS):
                raise UrdfError(path, f"<{_shown(parent.tag)}> attribute arm:{name[len(OURS):]}",
                                "unknown attribute of our namespace", "arm:motor and arm:elastic elements only")
        for child in parent:
            if not child.tag.startswith(OURS):
                continue
            local = child.tag[len(OURS):]
            if local not in schema.ELEMENTS:
                raise UrdfError(path, f"<arm:{local}>", "unknown element of our namespace",
                                ", ".join(f"<arm:{e}>" for e in schema.ELEMENTS))
            if parent.tag != "actuator":
                raise UrdfError(path, f"<arm:{local}> in <{_shown(parent.tag)}>", "misplaced",
                                f"<arm:{local}> inside an <actuator> of a <transmission>")
            if len(child):
                raise UrdfError(path, f"<arm:{local}> <{_shown(child[0].tag)}>", "unknown element",
                                "attributes only, no child elements")


def _unique(items: tuple, kind: str, path) -> tuple:
    seen = set()
    for item in items:
        if item.name in seen:
            raise UrdfError(path, f"{kind} {item.name!r}", "duplicate name", f"one {kind} per name")
        seen.add(item.name)
    return items


def _check_tree(links: tuple[Link, ...], joints: tuple[Joint, ...], path) -> None:
    names = {l.name for l in links}
    children = set()
    for joint in joints:
        for role in ("parent", "child"):
            if getattr(joint, role) not in names:
                raise UrdfError(path, f"joint {joint.name!r} <{role} link>", f"no link {getattr(joint, role)!r}",
                                "the name of a <link> of the file")
        if joint.child in children:
            raise UrdfError(path, f"joint {joint.name!r} <child link>", f"link {joint.child!r} has two parents",
                            "a tree: every link the child of one joint at most")
        children.add(joint.child)
    roots = [l.name for l in links if l.name not in children]
    if len(roots) != 1:
        raise UrdfError(path, "<robot>", f"{len(roots)} root links ({', '.join(roots) or 'no link'})",
                        "a tree of links and joints with one root link, the base")
    reached, frontier = set(roots), list(roots)
    while frontier:
        parent = frontier.pop()
        found = [j.child for j in joints if j.parent == parent]
        reached.update(found)
        frontier += found
    cut_off = [l.name for l in links if l.name not in reached]
    if cut_off:
        raise UrdfError(path, f"link {cut_off[0]!r}", f"not connected to the base {roots[0]!r}",
                        "a tree of links and joints with one root link, the base")


def _shown(tag) -> str:
    """A tag as the file wrote it with our prefix: ``arm:motor`` for ours, the tag itself for the rest."""
    return "arm:" + tag[len(OURS):] if tag.startswith(OURS) else tag


# --- links -----------------------------------------------------------------------------------------------------

def _materials(root: ET.Element, path) -> dict:
    """Robot-level ``<material name>`` → rgba, for visuals that name one."""
    found = {}
    for element in root.findall("material"):
        rgba = _rgba(element, path, f"material {element.get('name')!r}")
        if rgba is not None:
            found[element.get("name")] = rgba
    return found


def _rgba(material: ET.Element, path, where: str):
    color = material.find("color")
    if color is None:
        return None
    values = vector(color.get("rgba"), path, f"{where} <color rgba>", 4, low=0.0)
    if max(values) > 1.0:
        raise UrdfError(path, f"{where} <color rgba>", f"{color.get('rgba')!r} is out of range", "4 numbers in [0, 1]")
    return values


def _link(element: ET.Element, context: _Context) -> Link:
    name = _name(element, "link", context.path)
    inertial = element.find("inertial")
    visuals = tuple(_visual(v, f"link {name!r} <visual {i}>", context) for i, v in enumerate(element.findall("visual")))
    return Link(name, None if inertial is None else _inertial(inertial, f"link {name!r}", context.path), visuals)


def _inertial(element: ET.Element, where: str, path) -> Inertial:
    mass = element.find("mass")
    mass = number(None if mass is None else mass.get("value"), path, f"{where} <mass value>", low=0.0)
    inertia = element.find("inertia")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    values = tuple(number("0" if inertia is None else inertia.get(k, "0"), path, f"{where} <inertia {k}>")
                   for k in keys)
    return Inertial(_origin(element, path, where), mass, values)


def _visual(element: ET.Element, where: str, context: _Context) -> Visual:
    geometry = element.find("geometry")
    shapes = [] if geometry is None else list(geometry)
    if len(shapes) != 1:
        raise UrdfError(context.path, f"{where} <geometry>", f"{len(shapes)} shapes",
                        "one of box, cylinder, sphere, mesh")
    shape = _shape(shapes[0], f"{where} <{shapes[0].tag}>", context)
    return Visual(shape, _origin(element, context.path, where), _visual_color(element, where, context))


def _shape(e: ET.Element, where: str, context: _Context):
    path = context.path
    if e.tag == "box":
        return Box(vector(e.get("size"), path, f"{where} size", 3, low=0.0))
    if e.tag == "cylinder":
        return Cylinder(number(e.get("radius"), path, f"{where} radius", low=0.0),
                        number(e.get("length"), path, f"{where} length", low=0.0))
    if e.tag == "sphere":
        return Sphere(number(e.get("radius"), path, f"{where} radius", low=0.0))
    if e.tag == "mesh":
        uri = e.get("filename")
        if not uri:
            raise UrdfError(path, f"{where} filename", "missing", "a mesh file's package://, file:// or path")
        scale = vector(e.get("scale"), path, f"{where} scale", 3) if e.get("scale") is not None else (1.0, 1.0, 1.0)
        folder = None if path is None else path.parent
        filename = str(meshes.resolve(uri, folder, context.package_roots, path, f"{where} filename")) \
            if context.check_meshes else uri
        return Mesh(filename, uri, scale)
    raise UrdfError(path, where, "unknown shape", "box, cylinder, sphere, mesh")


def _visual_color(element: ET.Element, where: str, context: _Context):
    material = element.find("material")
    if material is None:
        return None
    own = _rgba(material, context.path, f"{where} <material>")
    return own if own is not None else context.materials.get(material.get("name"))


# --- joints ----------------------------------------------------------------------------------------------------

def _joint(element: ET.Element, path) -> Joint:
    name = _name(element, "joint", path)
    where = f"joint {name!r}"
    kind = element.get("type")
    if kind in REFUSED_TYPES:
        raise UrdfError(path, f"{where} type", f"{kind!r}: fixed base only", ", ".join(JOINT_TYPES))
    if kind not in JOINT_TYPES:
        raise UrdfError(path, f"{where} type", f"{kind!r} is not a joint type", ", ".join(JOINT_TYPES))
    dynamics = element.find("dynamics")
    mimic = element.find("mimic")
    limit = _limit(element, path, where)
    if kind == "continuous":   # a continuous joint has no position limits, whatever <limit> says
        limit = replace(limit, lower=None, upper=None)
    return Joint(name, kind, _link_of(element, "parent", where, path), _link_of(element, "child", where, path),
                 _origin(element, path, where), _axis(element, path, where) if kind != "fixed" else (1.0, 0.0, 0.0),
                 limit,
                 _dynamics_value(dynamics, "damping", path, where), _dynamics_value(dynamics, "friction", path, where),
                 None if mimic is None else mimic.get("joint"))


def _link_of(element: ET.Element, role: str, where: str, path) -> str:
    found = element.find(role)
    if found is None or not found.get("link"):
        raise UrdfError(path, f"{where} <{role} link>", "missing", "the name of a <link> of the file")
    return found.get("link")


def _axis(element: ET.Element, path, where: str) -> tuple[float, float, float]:
    axis = element.find("axis")
    if axis is None:
        return (1.0, 0.0, 0.0)
    values = vector(axis.get("xyz"), path, f"{where} <axis xyz>", 3)
    norm = math.sqrt(sum(v * v for v in values))
    if norm == 0.0:
        raise UrdfError(path, f"{where} <axis xyz>", "the zero vector", "a non-zero direction")
    return tuple(v / norm for v in values)


def _limit(element: ET.Element, path, where: str) -> Limit:
    limit = element.find("limit")
    if limit is None:
        return Limit()
    lows = {"lower": -math.inf, "upper": -math.inf, "velocity": 0.0, "effort": 0.0}
    values = {f: None if limit.get(f) is None else number(limit.get(f), path, f"{where} <limit {f}>", low=lows[f])
              for f in LIMIT_FIELDS}
    if values["lower"] is not None and values["upper"] is not None and values["lower"] > values["upper"]:
        raise UrdfError(path, f"{where} <limit lower upper>", f"lower {values['lower']:g} > upper {values['upper']:g}",
                        "lower <= upper")
    return Limit(**values)


def _dynamics_value(dynamics: ET.Element | None, name: str, path, where: str) -> float:
    if dynamics is None or dynamics.get(name) is None:
        return 0.0
    return number(dynamics.get(name), path, f"{where} <dynamics {name}>", low=0.0)


def _origin(element: ET.Element, path, where: str) -> Origin:
    origin = element.find("origin")
    if origin is None:
        return Origin()
    xyz = vector(origin.get("xyz"), path, f"{where} <origin xyz>", 3) if origin.get("xyz") is not None else Origin.xyz
    rpy = vector(origin.get("rpy"), path, f"{where} <origin rpy>", 3) if origin.get("rpy") is not None else Origin.rpy
    return Origin(xyz, rpy)


def _name(element: ET.Element, kind: str, path) -> str:
    name = element.get("name")
    if not name:
        raise UrdfError(path, f"<{kind}> name", "missing", f"a name on every <{kind}>")
    return name
