"""A URDF arm drawn from its own shapes, through the real processes: `arm run urdf-hold` of flex2's URDF (with
the limits its controller's design needs, and a mesh on its base) records /arm/markers at the display rate,
each frame the file's mesh, cylinders and spheres at the poses of the recorded joint states."""
import math
from pathlib import Path

import numpy as np
import pytest

from stack_helpers import REPO, arm

pytest.importorskip("pinocchio")
LIMITS = '<limit lower="-3.141592653589793" upper="3.141592653589793" velocity="10" effort="20"/>'
MARKER_TYPES = {"mesh": 10, "cylinder": 3, "sphere": 2}     # visualization_msgs/Marker's MESH_RESOURCE, …


def flex2_with_limits(folder: Path) -> Path:
    """flex2.urdf, both joints revolute within ±π with velocity and effort limits, and a mesh on the base."""
    text = (REPO / "src" / "arm_urdf" / "urdf" / "flex2.urdf").read_text()
    text = text.replace('<limit lower="-3.141592653589793" upper="3.141592653589793"/>', LIMITS)
    text = text.replace('<joint name="link2" type="continuous">', '<joint name="link2" type="revolute">')
    text = text.replace('<axis xyz="0 1 0"/>\n    <dynamics', f'<axis xyz="0 1 0"/>\n    {LIMITS}\n    <dynamics')
    text = text.replace('<link name="base"/>', '<link name="base"><visual><geometry><mesh filename="meshes/base '
                        'plate.stl" scale="0.001 0.001 0.002"/></geometry></visual></link>')
    assert text.count(LIMITS) == 2 and "continuous" not in text.split("-->", 1)[1]
    (folder / "meshes").mkdir()
    (folder / "meshes" / "base plate.stl").write_text("solid plate\nendsolid plate\n")
    (folder / "flex2.urdf").write_text(text)
    return folder / "flex2.urdf"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("urdf_markers")
    urdf = flex2_with_limits(folder)
    out = folder / "run"
    arm("run", "urdf-hold", "--set", f"urdf={urdf}", "--set", "duration=0.2", "--set", "q0=[0.3,-0.5]",
        "--set", "display_hz=30", "--no-plots", "--out", str(out))
    from arm_recording.bag_reader import read_bag
    return urdf, read_bag(out, topics=["/arm/markers", "/joint_states"])


def stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def arm_frames(bag):
    """{stamp: {(ns, id): marker}} of the arm's frames (not the reference's ghost)."""
    frames = {}
    for _, message in bag.messages["/arm/markers"]:
        if any(m.ns == "shapes" for m in message.markers):
            frames[stamp(message.markers[0].header)] = {(m.ns, m.id): m for m in message.markers}
    return frames


def test_the_arm_is_drawn_at_the_display_rate_from_the_files_shapes(run):
    urdf, bag = run
    frames = arm_frames(bag)
    every = round(1.0 / (30.0 * 1e-3))                        # steps between frames at Ts = 1 ms
    assert sorted(frames) == [k * 1_000_000 for k in range(0, 201, every)]
    for frame in frames.values():
        shapes = [frame[("shapes", i)] for i in range(5)]
        assert [m.type for m in shapes] == [MARKER_TYPES[k] for k in ("mesh", "cylinder", "sphere", "cylinder",
                                                                      "sphere")]
        mesh = shapes[0]
        assert mesh.mesh_resource == (urdf.parent / "meshes" / "base plate.stl").as_uri()
        assert (mesh.scale.x, mesh.scale.y, mesh.scale.z) == (0.001, 0.001, 0.002)
        assert [(m.scale.x, m.scale.z) for m in shapes[1:]] == [(0.04, 0.8), (0.1, 0.1)] * 2
        links = frame[("links", 0)]
        assert links.type == 5 and len(links.points) == 0     # every body has a visual: no stick


def test_each_solid_sits_where_the_recorded_joint_angles_put_it(run):
    _, bag = run
    frames = arm_frames(bag)
    states = {stamp(m.header): m for _, m in bag.messages["/joint_states"]}
    for t, frame in frames.items():
        q1, q2 = states[t].position[0], states[t].position[1]
        up1 = np.array([math.sin(q1), 0.0, math.cos(q1)])       # bars of 0.8 m from the upward vertical, about y
        up2 = np.array([math.sin(q1 + q2), 0.0, math.cos(q1 + q2)])
        centres = [0.4 * up1, 0.8 * up1, 0.8 * up1 + 0.4 * up2, 0.8 * up1 + 0.8 * up2]
        for i, (centre, turn) in enumerate(zip(centres, (q1, q1, q1 + q2, q1 + q2)), start=1):
            m = frame[("shapes", i)]
            p, o = m.pose.position, m.pose.orientation
            np.testing.assert_allclose([p.x, p.y, p.z], centre, atol=1e-12)
            assert math.hypot(o.x, o.y, o.z, o.w) == pytest.approx(1.0, abs=1e-12)
            assert abs(o.y * math.sin(turn / 2) + o.w * math.cos(turn / 2)) == pytest.approx(1.0, abs=1e-12)
    first = frames[0]
    np.testing.assert_allclose([first[("shapes", 4)].pose.position.x, first[("shapes", 4)].pose.position.z],
                               [0.8 * math.sin(0.3) + 0.8 * math.sin(-0.2), 0.8 * math.cos(0.3) +
                                0.8 * math.cos(-0.2)], atol=1e-12)   # at rest at q0 = (0.3, −0.5)
