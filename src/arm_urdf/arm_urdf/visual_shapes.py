"""A URDF link's ``<visual>`` elements as solids in the world frame (arm_common.arm_figure.Shape), from the
link's pose given by the forward kinematics.

A visual's frame is its ``<origin>`` in its link's frame: with the link at (R, p) in the world and the origin
at (R_v, p_v) in the link (R_v from the origin's fixed-axis roll, pitch, yaw: R_v = R_z(yaw) R_y(pitch)
R_x(roll)), the solid sits at (R R_v, p + R p_v). Its size becomes the scale a viewer's marker of the same
kind takes (box: its edges; cylinder: 2r, 2r, its length along z; sphere: 2r three times; mesh: the file's
scale factors), and a mesh's file its ``file://`` URI, which Foxglove and RViz load from the disk.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from arm_common.arm_figure import Shape
from arm_urdf.parts import Box, Cylinder, Mesh, Sphere, Visual


def scale_of(geometry) -> tuple[float, float, float]:
    """The marker scale of a URDF shape (module docstring) [m], or a mesh's scale factors."""
    if isinstance(geometry, Box):
        return tuple(float(v) for v in geometry.size)
    if isinstance(geometry, Cylinder):
        return (2.0 * geometry.radius, 2.0 * geometry.radius, float(geometry.length))
    if isinstance(geometry, Sphere):
        return (2.0 * geometry.radius,) * 3
    return tuple(float(v) for v in geometry.scale)


def kind_of(geometry) -> str:
    return {Box: "box", Cylinder: "cylinder", Sphere: "sphere", Mesh: "mesh"}[type(geometry)]


def mesh_uri(geometry) -> str:
    """A mesh's file as a file:// URI ("" for the other shapes); a relative path is taken from the working
    folder, where the file was found."""
    return Path(geometry.filename).absolute().as_uri() if isinstance(geometry, Mesh) else ""


def visual_offset(visual: Visual) -> pin.SE3:
    """The visual's frame in its link's frame: its <origin> (xyz [m], fixed-axis rpy [rad])."""
    return pin.SE3(pin.rpy.rpyToMatrix(np.array(visual.origin.rpy, dtype=float)),
                   np.array(visual.origin.xyz, dtype=float))


class LinkVisuals:
    """The visuals of one link, placed at any pose of that link: what does not move with it is computed once."""

    def __init__(self, visuals):
        self.visuals = tuple(visuals)
        self.offsets = [visual_offset(v) for v in self.visuals]
        self.fixed = [(kind_of(v.geometry), scale_of(v.geometry), v.rgba, mesh_uri(v.geometry))
                      for v in self.visuals]

    def shapes(self, rotation, origin) -> list[Shape]:
        """The link's solids with the link at (rotation (3, 3), origin (3,) [m]) in the world frame."""
        link = pin.SE3(np.asarray(rotation, dtype=float), np.asarray(origin, dtype=float))
        out = []
        for offset, (kind, scale, color, uri) in zip(self.offsets, self.fixed):
            placed = link * offset
            quaternion = pin.Quaternion(placed.rotation).coeffs()          # x, y, z, w
            out.append(Shape(kind, tuple(placed.translation), tuple(quaternion), scale, color, uri))
        return out
