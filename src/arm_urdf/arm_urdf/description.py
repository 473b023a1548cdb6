"""What a URDF says about an arm (`Description`), and the changes a study makes to it before modelling: fingers
locked, default motors, overridden values, a payload. `load` and `parse` read a file or a text
(`arm_urdf.reader`); the parts are those of `arm_urdf.parts`, re-exported here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from arm_urdf import reader, schema
from arm_urdf.errors import UrdfError
from arm_urdf.parts import (Actuator, Box, Cylinder, Elastic, Inertial, Joint, Limit, Link, Mesh, Motor, Origin,
                            Sphere, Visual, ideal_motor)
from arm_urdf.rigid_body import rigid_body_xml
from arm_urdf.values import number

__all__ = ["Description", "load", "parse", "UrdfError", "Actuator", "Box", "Cylinder", "Elastic", "Inertial", "Joint",
           "Limit", "Link", "Mesh", "Motor", "Origin", "Sphere", "Visual", "ideal_motor"]

@dataclass(frozen=True)
class Description:
    """What a URDF says: the robot's name, its joints and links in file order, and its actuators."""
    name: str
    path: Path | None
    joints: tuple[Joint, ...]
    links: tuple[Link, ...]
    actuators: tuple[Actuator, ...]

    def joint(self, name: str) -> Joint:
        return next(j for j in self.joints if j.name == name)

    @property
    def moving_joints(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if j.moving)

    def actuator_of(self, joint: str) -> Actuator | None:
        return next((a for a in self.actuators if a.joint == joint), None)

    def locked(self, names) -> "Description":
        """The joints `names` made fixed at position 0, their actuators dropped (e.g. a gripper's fingers)."""
        names = set(names)
        for name in sorted(names - {j.name for j in self.joints}):
            raise UrdfError(self.path, f"lock {name!r}", "no such joint", _listed(j.name for j in self.joints))
        joints = tuple(replace(j, type="fixed", mimic=None) if j.name in names else j for j in self.joints)
        return replace(self, joints=joints, actuators=tuple(a for a in self.actuators if a.joint not in names))

    def with_default_actuators(self, reduction: float | None) -> "Description":
        """Every moving joint without a transmission given an ideal motor behind `reduction`, named
        JOINT_motor; None leaves such joints passive."""
        if reduction is None:
            return self
        number(reduction, self.path, "default_reduction", low=0.0, low_open=True)
        taken = {a.name for a in self.actuators}
        added = []
        for joint in self.moving_joints:
            if self.actuator_of(joint.name) is None:
                name = f"{joint.name}_motor"
                if name in taken:
                    raise UrdfError(self.path, f"default actuator {name!r}", "duplicate name",
                                    "actuator names that differ from JOINT_motor")
                added.append(Actuator(name, joint.name, float(reduction), ideal_motor(), None, ""))
        return replace(self, actuators=self.actuators + tuple(added))

    def with_overrides(self, overrides) -> "Description":
        """Values replaced by name, for a robustness study: ``{"m1.stiffness": 480, "elbow.damping": 0.1}``.

        ACTUATOR.ATTRIBUTE for `reduction` and every attribute of the schema (validated by its ranges);
        JOINT.damping for a joint's viscous damping. A rigid actuator has no spring to override."""
        result = self
        for key, value in dict(overrides or {}).items():
            result = result._override(str(key), value)
        return result

    def _override(self, key: str, value) -> "Description":
        name, _, attribute = key.partition(".")
        actuator = next((a for a in self.actuators if a.name == name), None)
        if actuator is not None:
            changed = _override_actuator(actuator, attribute, value, self.path, key)
            return replace(self, actuators=tuple(changed if a is actuator else a for a in self.actuators))
        if any(j.name == name for j in self.joints) and attribute == "damping":
            damping = number(value, self.path, key, low=0.0)
            return replace(self, joints=tuple(replace(j, damping=damping) if j.name == name else j
                                              for j in self.joints))
        raise UrdfError(self.path, f"override {key!r}", "names no actuator attribute or joint damping",
                        "ACTUATOR.reduction, ACTUATOR.<schema attribute>, JOINT.damping")

    def with_payload(self, link: str, mass: float, xyz=(0.0, 0.0, 0.0), name: str = "payload") -> "Description":
        """A point mass [kg] at `xyz` [m] in `link`'s frame, as a link of its own fixed to `link`."""
        if not any(l.name == link for l in self.links):
            raise UrdfError(self.path, f"payload link {link!r}", "no such link", _listed(l.name for l in self.links))
        if any(l.name == name for l in self.links) or any(j.name == name for j in self.joints):
            raise UrdfError(self.path, f"payload name {name!r}", "duplicate name", "a name no link or joint has")
        mass = number(mass, self.path, "payload mass", low=0.0)
        body = Link(name, Inertial(Origin(), mass, (0.0,) * 6), ())
        joint = Joint(name, "fixed", link, name, Origin(tuple(float(v) for v in xyz)), (1.0, 0.0, 0.0), Limit(),
                      0.0, 0.0, None)
        return replace(self, links=self.links + (body,), joints=self.joints + (joint,))

    def require_limits(self, names=None, fields=("lower", "upper")) -> None:
        """UrdfError for the first of the joints `names` (default: every moving joint) that lacks one of the
        ``<limit>`` `fields`: for a caller (a controller's design, a set point check) that needs them."""
        for joint in self.moving_joints if names is None else (self.joint(n) for n in names):
            for field in fields:
                if getattr(joint.limit, field) is None:
                    raise UrdfError(self.path, f"joint {joint.name!r} <limit {field}>", "missing, and needed here",
                                    f"<limit {' '.join(f'{f}=...' for f in fields)}/> on the joint")

    def rigid_body_xml(self) -> str:
        """The links and joints alone, as a URDF for Pinocchio (`arm_urdf.rigid_body`)."""
        return rigid_body_xml(self.name, self.links, self.joints)


def load(path, *, package_roots=(), check_meshes: bool = True) -> Description:
    """The description of the URDF file at `path` (mesh URIs resolved from its folder)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise UrdfError(path, "file", f"cannot be read ({error.strerror})", "a readable URDF file") from None
    return parse(text, path=path, package_roots=package_roots, check_meshes=check_meshes)


def parse(text: str, *, path=None, package_roots=(), check_meshes: bool = True) -> Description:
    """The description in the URDF `text`; `path` names it in errors and anchors relative mesh paths."""
    path = None if path is None else Path(path)
    name, joints, links, actuators = reader.read(text, path, package_roots, check_meshes)
    return Description(name, path, joints, links, actuators)


def _listed(names) -> str:
    return ", ".join(names) or "none"


def _override_actuator(actuator: Actuator, attribute: str, value, path, key: str) -> Actuator:
    if attribute == "reduction":
        return replace(actuator, reduction=number(value, path, key, low=0.0, low_open=True))
    field = next((f for f in schema.FIELDS if f.attribute == attribute), None)
    if field is None:
        raise UrdfError(path, f"override {key!r}", f"{attribute!r} is not an actuator attribute",
                        "reduction, " + ", ".join(f.attribute for f in schema.FIELDS))
    checked = number(value, path, key, low=field.low, high=field.high, low_open=field.low_open,
                     finite=math.isfinite(field.high))
    if field.element == "motor":
        motor = replace(actuator.motor, **{attribute: checked})
        if actuator.elastic is not None and motor.rotor_inertia <= 0.0:
            raise UrdfError(path, f"override {key!r}", "an elastic actuator needs the rotor's inertia", "> 0")
        return replace(actuator, motor=motor)
    if actuator.elastic is None:
        raise UrdfError(path, f"override {key!r}", f"actuator {actuator.name!r} is rigid: it has no spring",
                        "an actuator with <arm:elastic>")
    return replace(actuator, elastic=replace(actuator.elastic, **{attribute: checked}))
