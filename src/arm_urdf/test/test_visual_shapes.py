"""A URDF link's visuals placed in the world (arm_urdf.visual_shapes): each shape's marker scale, a mesh's
file:// URI, and the pose R R_v, p + R p_v against rotations written out here and scipy's quaternions."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio")
from scipy.spatial.transform import Rotation  # noqa: E402

from arm_urdf.parts import Box, Cylinder, Mesh, Origin, Sphere, Visual  # noqa: E402
from arm_urdf.visual_shapes import LinkVisuals, kind_of, mesh_uri, scale_of  # noqa: E402


def rot_x(a):
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def rot_y(a):
    return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])


def rot_z(a):
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


def same_rotation(quaternion, rotation):
    """A quaternion (x, y, z, w) and a rotation matrix name the same rotation (q and −q alike)."""
    expected = Rotation.from_matrix(rotation).as_quat()
    assert abs(np.dot(quaternion, expected)) == pytest.approx(1.0, abs=1e-12)
    assert np.linalg.norm(quaternion) == pytest.approx(1.0, abs=1e-12)


def test_each_shape_has_the_scale_its_marker_takes():
    assert scale_of(Box((1.0, 0.1, 0.2))) == (1.0, 0.1, 0.2)                  # the edges
    assert scale_of(Cylinder(0.02, 0.8)) == (0.04, 0.04, 0.8)                 # diameter, diameter, length
    assert scale_of(Sphere(0.05)) == (0.1, 0.1, 0.1)                          # the diameter
    assert scale_of(Mesh("/m/a.stl", "package://p/a.stl", (0.001, 0.002, 0.5))) == (0.001, 0.002, 0.5)
    assert [kind_of(g) for g in (Box((1, 1, 1)), Cylinder(1, 1), Sphere(1), Mesh("a", "a", (1, 1, 1)))] == \
        ["box", "cylinder", "sphere", "mesh"]


def test_a_mesh_is_its_file_as_a_file_uri_absolute_and_quoted(tmp_path, monkeypatch):
    assert mesh_uri(Mesh("/opt/robot/meshes/link 1.dae", "package://robot/meshes/link 1.dae", (1, 1, 1))) == \
        "file:///opt/robot/meshes/link%201.dae"
    monkeypatch.chdir(tmp_path)
    assert mesh_uri(Mesh("meshes/a.stl", "meshes/a.stl", (1, 1, 1))) == f"file://{tmp_path}/meshes/a.stl"
    assert mesh_uri(Box((1, 1, 1))) == "" and mesh_uri(Sphere(1.0)) == ""


def test_a_visual_sits_at_its_origin_in_its_link_wherever_the_link_is():
    rpy = (0.4, -0.3, 1.1)
    visuals = LinkVisuals([Visual(Box((1.0, 0.1, 0.2)), Origin((0.5, 0.1, -0.2), rpy), (0.2, 0.4, 0.8, 1.0)),
                           Visual(Sphere(0.05), Origin(), None)])
    link_rotation = rot_z(0.7) @ rot_y(-1.2) @ rot_x(0.25)
    link_origin = np.array([1.0, -2.0, 0.5])
    box, sphere = visuals.shapes(link_rotation, link_origin)
    visual_rotation = rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0])           # URDF: fixed-axis roll, pitch, yaw
    np.testing.assert_allclose(box.position, link_origin + link_rotation @ [0.5, 0.1, -0.2], atol=1e-14)
    same_rotation(box.orientation, link_rotation @ visual_rotation)
    assert (box.kind, box.scale, box.color, box.mesh) == ("box", (1.0, 0.1, 0.2), (0.2, 0.4, 0.8, 1.0), "")
    np.testing.assert_allclose(sphere.position, link_origin, atol=1e-14)      # no origin: the link's frame
    same_rotation(sphere.orientation, link_rotation)
    assert (sphere.kind, sphere.scale, sphere.color) == ("sphere", (0.1, 0.1, 0.1), None)


def test_the_identity_link_pose_leaves_the_visual_where_its_origin_puts_it():
    (shape,) = LinkVisuals([Visual(Cylinder(0.04, 0.06), Origin((0.0, 0.0, 0.3), (math.pi / 2, 0.0, 0.0)),
                                   None)]).shapes(np.eye(3), np.zeros(3))
    np.testing.assert_allclose(shape.position, [0.0, 0.0, 0.3], atol=1e-15)
    np.testing.assert_allclose(shape.orientation, [math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4)],
                               atol=1e-15)                                    # a quarter turn about x
    assert shape.scale == (0.08, 0.08, 0.06)


def test_a_mesh_visual_keeps_its_scale_and_uri_at_every_pose(tmp_path):
    mesh = Mesh(str(tmp_path / "arm.stl"), "package://arm/arm.stl", (0.001, 0.001, 0.001))
    visuals = LinkVisuals([Visual(mesh, Origin(), (0.1, 0.2, 0.3, 1.0))])
    for angle in (0.0, 1.0):
        (shape,) = visuals.shapes(rot_z(angle), np.array([0.0, 0.0, angle]))
        assert shape.kind == "mesh" and shape.scale == (0.001, 0.001, 0.001)
        assert shape.mesh == Path(tmp_path / "arm.stl").as_uri() and shape.color == (0.1, 0.2, 0.3, 1.0)
        same_rotation(shape.orientation, rot_z(angle))
