"""An arm from a URDF drawn from its forward kinematics (arm_urdf.geometry)."""
from __future__ import annotations

import numpy as np
import pytest

from arm_urdf.geometry import geometry

pytest.importorskip("pinocchio")


def test_the_chain_runs_through_the_joints_to_the_end_of_the_arm():
    figure_of = geometry({"urdf": "flex1"})
    hanging = figure_of([0.0, 0.0])
    assert len(hanging.chain) == 3 and np.allclose(hanging.chain[:2], 0.0)   # base, the joint's frame
    assert np.allclose(hanging.chain[2], [0.0, 0.0, -0.3])                   # the bar's centre of mass, below
    assert np.allclose(hanging.motors, [[0.0, 0.0, 0.0]])
    raised = figure_of([np.pi / 2, np.pi / 2])                               # a quarter turn about y
    assert np.allclose(raised.chain[2], [-0.3, 0.0, 0.0], atol=1e-12)


def test_the_chain_follows_the_joint_angles():
    figure_of = geometry({"urdf": "rrr"})
    straight, bent = figure_of([0.0, 0.0, 0.0]), figure_of([np.pi / 2, 0.0, 0.0])
    assert len(straight.chain) == 6                    # base, three joints' frames, the tool, its mass
    reach = np.linalg.norm(straight.chain[-1] - straight.chain[0])
    assert np.linalg.norm(bent.chain[-1] - bent.chain[0]) == pytest.approx(reach, rel=1e-12)   # a rotation
    assert not np.allclose(bent.chain[-1], straight.chain[-1])


def test_rrr_drawn_from_its_joint_angles_by_hand():
    """rrr's bars of 1 m turn about −y in the x-z plane: bar k's joint at Σ_{i<k} (cos c_i, 0, sin c_i) with
    c_i = q1+…+qi; the tool at the end of bar 3, without mass of its own, ends the chain there."""
    q = np.array([0.5, -0.3, 0.9])
    c = np.cumsum(q)
    joints = [np.zeros(3)]
    for angle in c:
        joints.append(joints[-1] + [np.cos(angle), 0.0, np.sin(angle)])
    figure = geometry({"urdf": "rrr"})(q)
    np.testing.assert_allclose(figure.chain, [np.zeros(3)] + joints + [joints[-1]], atol=1e-12)
    np.testing.assert_allclose(figure.motors, joints[:3], atol=1e-12)


def test_an_elastic_arms_motors_sit_at_their_links_joints_and_its_rotors_are_not_drawn():
    figure_of = geometry({"urdf": "flex2"})
    straight = figure_of(np.zeros(4))          # two links, then two rotors: only the links' positions are read
    assert straight.motors.shape == (2, 3) and len(straight.chain) == 4
    np.testing.assert_allclose(figure_of([0.0, 0.0, 5.0, -5.0]).chain, straight.chain, atol=0)


def test_a_payload_on_the_end_of_the_chain_ends_the_drawing_there():
    plain = geometry({"urdf": "flex1"})([0.0, 0.0])
    loaded = geometry({"urdf": "flex1", "payload_mass": 1.0, "payload_xyz": [0.0, 0.0, -0.6]})([0.0, 0.0])
    assert len(loaded.chain) == len(plain.chain) + 1
    np.testing.assert_allclose(loaded.chain[-1], [0.0, 0.0, -0.6], atol=1e-12)


# --- the URDF's own solids ------------------------------------------------------------------------------------

def about_y(angle):
    """The quaternion (x, y, z, w) of a turn about y, up to its sign."""
    return np.array([0.0, np.sin(angle / 2), 0.0, np.cos(angle / 2)])


def same_turn(quaternion, expected):
    assert abs(np.dot(quaternion, expected)) == pytest.approx(1.0, abs=1e-12)


def test_flex2_is_drawn_from_its_cylinders_and_spheres_at_the_angles_of_the_state():
    # flex2.urdf: bars of 0.8 m turning about y from the upward vertical, link 2's angle relative to link 1; on
    # each bar a cylinder (r 0.02, l 0.8) centred at 0.4 m and a sphere (r 0.05) at its end.
    figure_of = geometry({"urdf": "flex2"})
    q1, q2 = 0.3, -1.1
    figure = figure_of([q1, q2, 0.9, 0.2])                                    # the rotors' angles do not show
    up1, up2 = np.array([np.sin(q1), 0, np.cos(q1)]), np.array([np.sin(q1 + q2), 0, np.cos(q1 + q2)])
    centres = [0.4 * up1, 0.8 * up1, 0.8 * up1 + 0.4 * up2, 0.8 * up1 + 0.8 * up2]
    assert [s.kind for s in figure.shapes] == ["cylinder", "sphere", "cylinder", "sphere"]
    for shape, centre, turn in zip(figure.shapes, centres, (q1, q1, q1 + q2, q1 + q2)):
        np.testing.assert_allclose(shape.position, centre, atol=1e-12)
        same_turn(shape.orientation, about_y(turn))
    assert [s.scale for s in figure.shapes] == [(0.04, 0.04, 0.8), (0.1, 0.1, 0.1)] * 2
    assert figure.shapes[0].color == (0.5, 0.5, 0.55, 1.0) and figure.shapes[1].color == (0.9, 0.3, 0.1, 1.0)
    assert all(s.mesh == "" for s in figure.shapes)
    np.testing.assert_allclose(figure.chain[-1], centres[-1], atol=1e-12)     # the tip: link 2's mass
    assert figure.sticks == (0,)                  # only the base, which has no visual, keeps its (null) stick


def test_the_solids_follow_pinocchios_forward_kinematics_of_rrr():
    pin = pytest.importorskip("pinocchio")
    from arm_urdf.builtin import own_file
    model = pin.buildModelFromUrdf(str(own_file("rrr")))
    data = model.createData()
    q = np.array([0.4, -0.9, 1.3])
    pin.framesForwardKinematics(model, data, q)
    figure = geometry({"urdf": "rrr"})(q)
    for shape, bar in zip(figure.shapes, ("bar1", "bar2", "bar3")):
        placement = data.oMf[model.getFrameId(bar)] * pin.SE3(np.eye(3), np.array([0.5, 0.0, 0.0]))
        np.testing.assert_allclose(shape.position, placement.translation, atol=1e-12)
        same_turn(shape.orientation, pin.Quaternion(placement.rotation).coeffs())
        assert shape.kind == "box" and shape.scale == (1.0, 0.1, 0.1)


ARM = """<robot name="sticks">
  <link name="base"><visual><geometry><box size="0.2 0.2 0.1"/></geometry></visual></link>
  <link name="upper"><inertial><origin xyz="0 0 0.25"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="lower"><inertial><origin xyz="0 0 0.2"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="shell"><visual><origin xyz="0 0 0.2"/><geometry><mesh filename="shell.stl" scale="0.001 0.001 0.002"/>
    </geometry></visual></link>
  <link name="hand"><inertial><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" velocity="1" effort="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="1" effort="10"/></joint>
  <joint name="cover" type="fixed"><parent link="lower"/><child link="shell"/></joint>
  <joint name="wrist" type="revolute"><parent link="lower"/><child link="hand"/><origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="1" effort="10"/></joint>
</robot>
"""


@pytest.fixture
def sticks_arm(tmp_path):
    (tmp_path / "shell.stl").write_bytes(b"solid shell\nendsolid shell\n")
    path = tmp_path / "sticks.urdf"
    path.write_text(ARM)
    return path


def test_a_link_without_a_visual_keeps_its_stick_and_one_dressed_by_a_fixed_child_does_not(sticks_arm):
    figure_of = geometry({"urdf": str(sticks_arm)})
    figure = figure_of([0.0, 0.5, 0.0])
    # chain: base, upper, lower, hand, the hand's mass; segment i starts on base, upper, lower, hand
    np.testing.assert_allclose(figure.chain[:4], [[0, 0, 0], [0, 0, 0], [0, 0, 0.5],
                                                  [0.4 * np.sin(0.5), 0, 0.5 + 0.4 * np.cos(0.5)]], atol=1e-12)
    assert figure.sticks == (1, 3)          # upper and hand bare; base has a box, lower the shell fixed to it
    box, shell = figure.shapes
    assert box.kind == "box" and box.color is None
    assert shell.kind == "mesh" and shell.scale == (0.001, 0.001, 0.002)
    assert shell.mesh == (sticks_arm.parent / "shell.stl").as_uri()
    np.testing.assert_allclose(shell.position, [0.2 * np.sin(0.5), 0, 0.5 + 0.2 * np.cos(0.5)], atol=1e-12)
    same_turn(shell.orientation, about_y(0.5))


def test_the_chain_ends_at_the_last_links_frame_when_it_has_no_mass_of_its_own():
    # rrr.urdf: three bars of 1 m along x at 0, the tool fixed at the end of the third, without an <inertial>
    straight = geometry({"urdf": "rrr"})([0.0, 0.0, 0.0])
    np.testing.assert_allclose(straight.chain, [[0, 0, 0], [0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [3, 0, 0]],
                               atol=1e-12)
    np.testing.assert_allclose(straight.motors, [[0, 0, 0], [1, 0, 0], [2, 0, 0]], atol=1e-12)


def test_an_arm_without_any_visual_is_drawn_as_today_its_whole_chain(tmp_path):
    text = ARM.replace('<visual><geometry><box size="0.2 0.2 0.1"/></geometry></visual>', "")
    text = text.replace('''<visual><origin xyz="0 0 0.2"/><geometry><mesh filename="shell.stl" scale="0.001 0.001 0.002"/>
    </geometry></visual>''', "")
    assert "<visual>" not in text
    (tmp_path / "bare.urdf").write_text(text)
    bare = geometry({"urdf": str(tmp_path / "bare.urdf")})([0.0, 0.0, 0.0])
    assert bare.shapes == () and bare.sticks is None and len(bare.chain) == 5
