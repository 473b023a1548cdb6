"""The parts of a robot's description, as read from its URDF: frozen values, SI units."""
from __future__ import annotations

from dataclasses import dataclass

from arm_urdf import schema


@dataclass(frozen=True)
class Origin:
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)   # m
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)   # rad, fixed-axis roll, pitch, yaw


@dataclass(frozen=True)
class Limit:
    """A joint's ``<limit>``; None where the file gives no value (rad or m, rad/s or m/s, N·m or N)."""
    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    effort: float | None = None


@dataclass(frozen=True)
class Joint:
    name: str
    type: str                              # one of JOINT_TYPES
    parent: str
    child: str
    origin: Origin
    axis: tuple[float, float, float]       # unit vector in the joint frame
    limit: Limit
    damping: float                         # N·m·s/rad (N·s/m): −damping·q̇ on the joint
    friction: float                        # N·m (N), Coulomb: read, not modelled
    mimic: str | None                      # the joint this one mimics

    @property
    def moving(self) -> bool:
        return self.type != "fixed"


@dataclass(frozen=True)
class Inertial:
    origin: Origin
    mass: float                                            # kg
    inertia: tuple[float, float, float, float, float, float]   # ixx ixy ixz iyy iyz izz about the origin, kg·m²


@dataclass(frozen=True)
class Box:
    size: tuple[float, float, float]       # m


@dataclass(frozen=True)
class Cylinder:
    radius: float                          # m
    length: float                          # m, along the visual frame's z


@dataclass(frozen=True)
class Sphere:
    radius: float                          # m


@dataclass(frozen=True)
class Mesh:
    filename: str                          # the resolved file (absolute), or the URI when meshes are not checked
    uri: str                               # as the URDF wrote it
    scale: tuple[float, float, float]


@dataclass(frozen=True)
class Visual:
    geometry: Box | Cylinder | Sphere | Mesh
    origin: Origin
    rgba: tuple[float, float, float, float] | None   # the material's colour, when it has one


@dataclass(frozen=True)
class Link:
    name: str
    inertial: Inertial | None
    visuals: tuple[Visual, ...]


@dataclass(frozen=True)
class Motor:
    """A DC motor behind a reduction: SI, motor side (see `arm_urdf.schema.FIELDS`)."""
    torque_constant: float     # N·m/A
    resistance: float          # Ω
    inductance: float          # H
    rotor_inertia: float       # kg·m²
    viscous_friction: float    # N·m·s/rad
    current_limit: float       # A (inf: none)


@dataclass(frozen=True)
class Elastic:
    """A series spring between rotor and link, link side."""
    stiffness: float           # N·m/rad (N/m)
    damping: float             # N·m·s/rad (N·s/m)


@dataclass(frozen=True)
class Actuator:
    name: str
    joint: str
    reduction: float           # N: motor angle = N · joint angle (rad/m for a prismatic joint)
    motor: Motor
    elastic: Elastic | None
    transmission: str          # the transmission it came from ("" for a default actuator)


def ideal_motor() -> Motor:
    """The motor of an actuator without ``<arm:motor>``: the schema's defaults, 1 N·m/A."""
    values = {f.attribute: f.default for f in schema.fields_of("motor")}
    values["torque_constant"] = schema.IDEAL_TORQUE_CONSTANT
    return Motor(**values)
