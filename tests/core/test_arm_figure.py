"""The arms' geometry, the 3D view's frame pairing and its markers: plain numpy, no DDS."""
import math

import numpy as np
import pytest

from arm_common import system
from arm_common.arm_figure import ArmFigure, planar_chain
from arm_sim.display import MAX_PENDING, FramePairing, display_every


def figure(name, positions, **config):
    s = system.get(name)
    from arm_sim.parameters import sim_schema
    from arm_common.parameters import validate
    c = validate(sim_schema(name), {"system": name, **config})
    return s.figure_function(c)(positions)


def test_every_registered_system_has_a_geometry_that_draws_its_joints():
    for name, s in system.registry().items():
        f = figure(name, np.zeros(len(s.joint_names)))
        assert f.chain.shape[1] == 3 and len(f.chain) >= 2 and len(f.motors) >= 1, name
        assert np.all(np.isfinite(f.chain)), name


def test_flex2_upright_at_zero_and_folded_by_theta2():
    f = figure("flex2", [0.0, 0.0, 0.0, 0.0], L1=0.8, L2=0.5)
    np.testing.assert_allclose(f.chain, [[0, 0, 0], [0, 0, 0.8], [0, 0, 1.3]], atol=1e-12)
    f = figure("flex2", [math.pi / 2, math.pi / 2, math.pi / 2, 0.0], L1=0.8, L2=0.5)
    np.testing.assert_allclose(f.chain[1], [0.8, 0, 0], atol=1e-12)      # link 1 horizontal
    np.testing.assert_allclose(f.chain[2], [0.8, 0, -0.5], atol=1e-12)   # link 2 relative: pointing down
    np.testing.assert_allclose(f.motors, f.chain[:2])
    # the rotor marks follow the motor angles, not the links: motor 2 at 0 lies along link 1
    np.testing.assert_allclose(f.rotor_marks[0] / np.linalg.norm(f.rotor_marks[0]), [1, 0, 0], atol=1e-12)
    d = f.rotor_marks[1] - f.chain[1]
    np.testing.assert_allclose(d / np.linalg.norm(d), [1, 0, 0], atol=1e-12)


def test_rrr_tip_is_the_models_forward_kinematics():
    from arm_models.rrr.model import RrrParams, forward_kinematics
    q = np.array([0.3, -0.7, 1.1])
    lengths = (1.0, 0.8, 0.5)
    f = figure("rrr", q, lengths=list(lengths))
    x, y, _ = forward_kinematics(q, RrrParams(lengths=lengths))
    np.testing.assert_allclose(f.chain[-1], [x, 0.0, y], atol=1e-12)
    phi = np.cumsum(q)
    np.testing.assert_allclose(f.chain[1], [math.cos(phi[0]), 0.0, math.sin(phi[0])], atol=1e-12)


def test_rpp_cylindrical_coordinates():
    from arm_models.rpp.geometry import BASE_HEIGHT
    f = figure("rpp", [math.pi / 2, 0.2, 0.5])
    np.testing.assert_allclose(f.chain[-1], [0.0, 0.5, BASE_HEIGHT + 0.2], atol=1e-12)
    # Under LQR the sim's /joint_states carries the design models' auxiliary states after the joints.
    with_aux = figure("rpp", [math.pi / 2, 0.2, 0.5, 7.0, -3.0])
    np.testing.assert_array_equal(with_aux.chain, f.chain)


def test_flex1_hangs_down_at_zero():
    f = figure("flex1", [0.0, 0.0], L=0.3)
    np.testing.assert_allclose(f.chain[-1], [0, 0, -0.6], atol=1e-12)


def test_planar_chain_and_reach():
    chain = planar_chain((1.0, 1.0), (0.0, math.pi / 2))
    np.testing.assert_allclose(chain, [[0, 0, 0], [1, 0, 0], [1, 0, 1]], atol=1e-12)
    assert ArmFigure(chain, chain[:1]).reach == pytest.approx(math.sqrt(2))


def test_display_every():
    assert display_every(30.0, 1e-3) == 33
    assert display_every(30.0, 0.1) == 1          # never less than one step
    assert display_every(0.0, 1e-3) is None


def test_frames_pair_state_and_reference_by_stamp_in_either_order():
    p = FramePairing(("a", "b"))
    assert p.state(10, [1.0, 2.0], [0.0, 0.0]) is None                # reference not in yet
    ref, e, de = p.reference(10, ("b", "a"), [5.0, 0.5], [1.0, 0.0])   # matched by name, not by order
    np.testing.assert_allclose(ref, [0.5, 5.0])
    np.testing.assert_allclose(e, [0.5, -3.0])
    np.testing.assert_allclose(de, [0.0, -1.0])
    assert p.reference(20, ("a", "b"), [0.0, 0.0], [0.0, 0.0]) is None    # reference first (sent ahead)
    assert p.state(20, [1.0, 1.0], [0.0, 0.0]) is not None
    assert p.state(20, [1.0, 1.0], [0.0, 0.0]) is None                     # a re-sent state pairs once only
    assert p.reference(30, ("a",), [0.0], [0.0]) is None                   # lacks joint b: never paired
    for k in range(MAX_PENDING * 3):
        p.state(1000 + k, [0.0, 0.0], [0.0, 0.0])                          # no reference ever: bounded
    assert len(p.states) <= MAX_PENDING


def test_markers_are_the_cdr_of_the_figure_as_rosbags_writes_it():
    from rosbags.typesys import Stores, get_typestore
    from arm_sim.markers import LINE_STRIP, arm_markers, ghost_markers
    store = get_typestore(Stores.ROS2_JAZZY)
    f = figure("flex2", [0.1, 0.2, 0.3, 0.4])
    raw = arm_markers(f, 1_500_000_007, size=1.6)
    arm = store.deserialize_cdr(raw, "visualization_msgs/msg/MarkerArray")
    assert store.serialize_cdr(arm, "visualization_msgs/msg/MarkerArray") == raw   # byte for byte
    kinds = {m.ns: m for m in arm.markers}
    assert set(kinds) == {"links", "motors", "rotor_marks"}
    links = kinds["links"]
    assert links.type == LINE_STRIP and links.header.frame_id == "world" and links.pose.orientation.w == 1.0
    assert (links.header.stamp.sec, links.header.stamp.nanosec) == (1, 500_000_007)
    assert links.scale.x == pytest.approx(0.03 * 1.6)
    np.testing.assert_array_equal([[p.x, p.y, p.z] for p in links.points], f.chain)
    marks = [[p.x, p.y, p.z] for p in kinds["rotor_marks"].points]     # (centre, mark) per motor
    np.testing.assert_array_equal(marks[0::2], f.motors)
    np.testing.assert_array_equal(marks[1::2], f.rotor_marks)
    raw = ghost_markers(f, 0, size=1.6)
    ghost = store.deserialize_cdr(raw, "visualization_msgs/msg/MarkerArray")
    assert store.serialize_cdr(ghost, "visualization_msgs/msg/MarkerArray") == raw
    assert [m.ns for m in ghost.markers] == ["reference"] and ghost.markers[0].color.a < 1.0
    no_marks = ArmFigure(f.chain, f.motors)
    assert [m.ns for m in store.deserialize_cdr(arm_markers(no_marks, 0, 1.0),
                                                 "visualization_msgs/msg/MarkerArray").markers] == ["links", "motors"]
