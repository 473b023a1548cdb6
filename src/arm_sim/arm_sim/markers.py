"""An ArmFigure as visualization_msgs/MarkerArray CDR bytes (Foxglove's 3D panel, RViz): the links as a line
strip, the motors as spheres with their rotor marks, and the reference as a translucent ghost of the links.

The bytes are written here, field by field in the order of visualization_msgs/msg/Marker (Jazzy), as the
per-step messages are (arm_common.cdr): building rclpy's Marker objects and serialising them cost about a
millisecond per frame, which a lockstep step cannot spare. A unit test compares the bytes with rosbags'
serialiser. Every marker keeps its namespace and id from frame to frame, so a viewer replaces it in place.
"""
from __future__ import annotations

import struct

import numpy as np

from arm_common.arm_figure import ArmFigure
from arm_common.cdr import ENCAPSULATION

FRAME_ID = "world"
LINE_STRIP, LINE_LIST, SPHERE_LIST = 4, 5, 7      # visualization_msgs/Marker's type constants
ADD = 0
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


def _marker(w: _Writer, ns: str, kind: int, stamp_ns: int, points: np.ndarray, width: float, color) -> None:
    w.stamp_and_frame(stamp_ns, FRAME_ID)
    w.string(ns)
    w.pack("iii", 4, 0, kind, ADD)                                   # id, type, action
    w.pack("7d", 8, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)               # pose: origin, identity
    w.pack("3d", 8, width, width, width)                             # scale
    w.pack("4f", 4, *color)                                          # color
    w.pack("iI?", 4, 0, 0, False)                                    # lifetime 0 (forever), frame_locked
    w.pack("I", 4, len(points))
    if len(points):
        w.align(8)
        w.buf += np.ascontiguousarray(points, dtype="<f8").tobytes()
    w.pack("I", 4, 0)                                                # colors
    w.string("")                                                     # texture_resource
    w.stamp_and_frame(0, "")                                         # texture: header,
    w.string("")                                                     # format,
    w.pack("I", 4, 0)                                                # data
    w.pack("I", 4, 0)                                                # uv_coordinates
    w.string("")                                                     # text
    w.string("")                                                     # mesh_resource
    w.string("")                                                     # mesh_file: filename,
    w.pack("I", 4, 0)                                                # data
    w.pack("?", 1, False)                                            # mesh_use_embedded_materials


def _array(stamp_ns: int, markers: list) -> bytes:
    w = _Writer()
    w.pack("I", 4, len(markers))
    for marker in markers:
        ns, kind, points, width, color = marker
        _marker(w, ns, kind, stamp_ns, points, width, color)
    return bytes(w.buf)


def arm_markers(figure: ArmFigure, stamp_ns: int, size: float) -> bytes:
    """The arm at one step: links, motors and (when the figure has them) the rotor marks; `size` [m] (the arm's
    reach) scales the lines and spheres."""
    markers = [("links", LINE_STRIP, figure.chain, 0.03 * size, LINK_COLOR),
               ("motors", SPHERE_LIST, figure.motors, 0.08 * size, MOTOR_COLOR)]
    if figure.rotor_marks is not None:
        pairs = np.stack([figure.motors, figure.rotor_marks], axis=1).reshape(-1, 3)   # centre, mark, centre, …
        markers.append(("rotor_marks", LINE_LIST, pairs, 0.015 * size, MARK_COLOR))
    return _array(stamp_ns, markers)


def ghost_markers(figure: ArmFigure, stamp_ns: int, size: float) -> bytes:
    """The reference's arm at one step, translucent."""
    return _array(stamp_ns, [("reference", LINE_STRIP, figure.chain, 0.03 * size, GHOST_COLOR)])
