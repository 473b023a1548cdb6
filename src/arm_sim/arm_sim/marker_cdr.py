"""An ArmFigure as visualization_msgs/MarkerArray CDR bytes (Foxglove's 3D panel, RViz): the links as a line
strip, the motors as spheres with their rotor marks, the arm's own solids (a URDF's boxes, cylinders, spheres
and meshes) each as a marker of its type at its pose, with the links that have none as sticks, and the reference
as a translucent ghost of the links.

The bytes are written here, field by field in the order of visualization_msgs/msg/Marker (Jazzy), as the
per-step messages are (arm_common.cdr): building rclpy's Marker objects and serialising them cost about a
millisecond per frame, which a lockstep step cannot spare. A unit test compares the bytes with rosbags'
serialiser. Every marker keeps its namespace and id from frame to frame, so a viewer replaces it in place.
"""
from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

from arm_common.arm_figure import ArmFigure, Shape
from arm_common.cdr import ENCAPSULATION

FRAME_ID = "world"
CUBE, SPHERE, CYLINDER, LINE_STRIP, LINE_LIST, SPHERE_LIST, MESH_RESOURCE = 1, 2, 3, 4, 5, 7, 10   # Marker's types
SHAPE_TYPES = {"box": CUBE, "cylinder": CYLINDER, "sphere": SPHERE, "mesh": MESH_RESOURCE}
ADD = 0
IDENTITY = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
LINK_COLOR = (0.55, 0.6, 0.68, 1.0)
MOTOR_COLOR = (0.95, 0.55, 0.1, 1.0)
MARK_COLOR = (0.1, 0.1, 0.1, 1.0)
GHOST_COLOR = (0.2, 0.8, 0.3, 0.35)
_NS = 1_000_000_000


class _Writer:
    """CDR (little endian) after the 4-byte encapsulation; alignment counts from the payload's start."""

    def __init__(self):
        self.buf = bytearray(ENCAPSULATION)

    def align(self, n: int) -> None:
        self.buf += bytes((-(len(self.buf) - len(ENCAPSULATION))) % n)

    def pack(self, fmt: str, size: int, *values) -> None:
        self.align(size)
        self.buf += struct.pack("<" + fmt, *values)

    def string(self, text: str) -> None:
        raw = text.encode()
        self.pack("I", 4, len(raw) + 1)
        self.buf += raw + b"\x00"

    def stamp_and_frame(self, stamp_ns: int, frame_id: str) -> None:   # std_msgs/Header
        self.pack("iI", 4, stamp_ns // _NS, stamp_ns % _NS)
        self.string(frame_id)


class _Spec(NamedTuple):
    """One Marker's fields that differ between the parts of a figure."""
    ns: str
    kind: int
    color: tuple
    scale: tuple
    points: np.ndarray | tuple = ()
    pose: tuple = IDENTITY                   # position x y z, orientation x y z w
    id: int = 0
    mesh: str = ""
    embedded: bool = False                   # mesh_use_embedded_materials


def _empty_textured() -> bytes:
    """The fields from `colors` to `text`, which every marker leaves empty: they start 4-aligned (after a count
    or the points' doubles) and hold no 8-byte value, so their bytes never change; written once, here."""
    w = _Writer()                                                    # its payload starts 4-aligned too
    w.pack("I", 4, 0)                                                # colors
    w.string("")                                                     # texture_resource
    w.stamp_and_frame(0, "")                                         # texture: header,
    w.string("")                                                     # format,
    w.pack("I", 4, 0)                                                # data (the texture's bytes)
    w.pack("I", 4, 0)                                                # uv_coordinates
    w.string("")                                                     # text
    return bytes(w.buf[len(ENCAPSULATION):])


_EMPTY_TEXTURED = _empty_textured()


def _marker(w: _Writer, spec: _Spec, stamp_ns: int) -> None:
    w.stamp_and_frame(stamp_ns, FRAME_ID)
    w.string(spec.ns)
    w.pack("iii", 4, spec.id, spec.kind, ADD)                        # id, type, action
    # pose (position, orientation), scale, color, lifetime 0 (forever), frame_locked: no padding between them
    w.pack("10d4fiI?", 8, *spec.pose, *spec.scale, *spec.color, 0, 0, False)
    w.pack("I", 4, len(spec.points))
    if len(spec.points):
        w.align(8)
        w.buf += np.ascontiguousarray(spec.points, dtype="<f8").tobytes()
    w.align(4)
    w.buf += _EMPTY_TEXTURED
    w.string(spec.mesh)                                              # mesh_resource
    w.string("")                                                     # mesh_file: filename,
    w.pack("I", 4, 0)                                                # data (the mesh's bytes)
    w.pack("?", 1, spec.embedded)                                    # mesh_use_embedded_materials


def _array(stamp_ns: int, specs: list[_Spec]) -> bytes:
    w = _Writer()
    w.pack("I", 4, len(specs))
    for spec in specs:
        _marker(w, spec, stamp_ns)
    return bytes(w.buf)


def _line(ns: str, kind: int, points, width: float, color) -> _Spec:
    return _Spec(ns, kind, color, (width, width, width), np.asarray(points, dtype=float).reshape(-1, 3))


def _links(figure: ArmFigure, width: float) -> _Spec:
    """The chain as one line strip; with the figure's solids, only its sticks, as a line list of their ends."""
    if figure.sticks is None:
        return _line("links", LINE_STRIP, figure.chain, width, LINK_COLOR)
    ends = np.array([(i, i + 1) for i in figure.sticks], dtype=int).reshape(-1)
    return _line("links", LINE_LIST, figure.chain[ends], width, LINK_COLOR)


def _solid(index: int, shape: Shape) -> _Spec:
    """A shape as its Marker: a mesh without a colour of its own keeps the file's materials (rgba all 0 and
    mesh_use_embedded_materials, as RViz and Foxglove read them), a solid without one is the links' grey."""
    embedded = shape.kind == "mesh" and shape.color is None
    color = shape.color
    if color is None:
        color = (0.0, 0.0, 0.0, 0.0) if embedded else LINK_COLOR
    return _Spec("shapes", SHAPE_TYPES[shape.kind], tuple(color), tuple(shape.scale),
                 pose=(*shape.position, *shape.orientation), id=index, mesh=shape.mesh, embedded=embedded)


def arm_markers(figure: ArmFigure, stamp_ns: int, size: float) -> bytes:
    """The arm at one step: links, motors, (when the figure has them) the rotor marks, and its solids, one
    marker each (namespace "shapes", id its index); `size` [m] (the arm's reach) scales the lines and spheres."""
    markers = [_links(figure, 0.03 * size), _line("motors", SPHERE_LIST, figure.motors, 0.08 * size, MOTOR_COLOR)]
    if figure.rotor_marks is not None:
        pairs = np.stack([figure.motors, figure.rotor_marks], axis=1)   # centre, mark, centre, … once flattened
        markers.append(_line("rotor_marks", LINE_LIST, pairs, 0.015 * size, MARK_COLOR))
    markers += [_solid(i, shape) for i, shape in enumerate(figure.shapes)]
    return _array(stamp_ns, markers)


def ghost_markers(figure: ArmFigure, stamp_ns: int, size: float) -> bytes:
    """The reference's arm at one step, translucent: its whole chain."""
    return _array(stamp_ns, [_line("reference", LINE_STRIP, figure.chain, 0.03 * size, GHOST_COLOR)])
