"""An ArmFigure as visualization_msgs/MarkerArray CDR bytes (arm_sim.marker_cdr), byte for byte what rosbags'
serialiser writes for the same markers."""
import numpy as np
import pytest

from arm_common.arm_figure import ArmFigure, Shape
from arm_sim import marker_cdr
from arm_sim.marker_cdr import LINE_LIST, LINE_STRIP, SPHERE_LIST, arm_markers, ghost_markers

rosbags_typesys = pytest.importorskip("rosbags.typesys")
store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
ARRAY = "visualization_msgs/msg/MarkerArray"

# Two links and two motors with their rotor marks (flex2's shape at some instant).
FIGURE = ArmFigure(chain=[[0, 0, 0], [0.3, 0, 0.7], [0.9, 0, 1.1]], motors=[[0, 0, 0], [0.3, 0, 0.7]],
                   rotor_marks=[[0.1, 0, 0.05], [0.42, 0, 0.66]])


def markers(raw):
    msg = store.deserialize_cdr(raw, ARRAY)
    assert bytes(store.serialize_cdr(msg, ARRAY)) == raw       # byte for byte
    return {m.ns: m for m in msg.markers}


def points(marker):
    return [[p.x, p.y, p.z] for p in marker.points]


def test_the_marker_types_are_visualization_msgs_own():
    assert (LINE_STRIP, LINE_LIST, SPHERE_LIST, marker_cdr.ADD) == (4, 5, 7, 0)


def test_markers_are_the_cdr_of_the_figure_as_rosbags_writes_it():
    raw = arm_markers(FIGURE, 1_500_000_007, size=1.6)
    kinds = markers(raw)
    assert list(kinds) == ["links", "motors", "rotor_marks"]
    links = kinds["links"]
    assert links.type == LINE_STRIP and links.header.frame_id == "world" and links.pose.orientation.w == 1.0
    assert (links.header.stamp.sec, links.header.stamp.nanosec) == (1, 500_000_007)
    assert links.scale.x == pytest.approx(0.03 * 1.6)
    np.testing.assert_array_equal(points(links), FIGURE.chain)
    marks = points(kinds["rotor_marks"])                       # (centre, mark) per motor
    np.testing.assert_array_equal(marks[0::2], FIGURE.motors)
    np.testing.assert_array_equal(marks[1::2], FIGURE.rotor_marks)
    raw = ghost_markers(FIGURE, 0, size=1.6)
    ghost = markers(raw)
    assert list(ghost) == ["reference"] and ghost["reference"].color.a < 1.0
    no_marks = ArmFigure(FIGURE.chain, FIGURE.motors)
    assert list(markers(arm_markers(no_marks, 0, 1.0))) == ["links", "motors"]


def test_each_part_has_its_type_width_and_colour_and_every_marker_is_added_forever():
    kinds = markers(arm_markers(FIGURE, 2_000_000_000, size=2.0))
    expected = {"links": (LINE_STRIP, 0.06, (0.55, 0.6, 0.68, 1.0)), "motors": (SPHERE_LIST, 0.16, (0.95, 0.55, 0.1, 1.0)),
                "rotor_marks": (LINE_LIST, 0.03, (0.1, 0.1, 0.1, 1.0))}    # slate grey, orange, near black
    for ns, (kind, width, color) in expected.items():
        m = kinds[ns]
        assert (m.type, m.id, m.action) == (kind, 0, 0), ns
        assert (m.scale.x, m.scale.y, m.scale.z) == pytest.approx((width, width, width)), ns
        assert (m.color.r, m.color.g, m.color.b, m.color.a) == pytest.approx(color), ns
        assert (m.lifetime.sec, m.lifetime.nanosec, m.frame_locked) == (0, 0, False), ns
        assert (m.pose.position.x, m.pose.position.y, m.pose.position.z) == (0.0, 0.0, 0.0)
        assert (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z) == (0.0, 0.0, 0.0)
        assert m.text == "" and m.mesh_resource == "" and len(m.colors) == 0 and not m.mesh_use_embedded_materials
    np.testing.assert_array_equal(points(kinds["motors"]), FIGURE.motors)


def test_the_ghost_is_the_reference_chain_translucent_green():
    (ghost,) = markers(ghost_markers(FIGURE, 7, size=1.0)).values()
    assert ghost.ns == "reference" and ghost.type == LINE_STRIP and ghost.scale.x == pytest.approx(0.03)
    assert (ghost.color.r, ghost.color.g, ghost.color.b, ghost.color.a) == pytest.approx((0.2, 0.8, 0.3, 0.35))
    assert (ghost.header.stamp.sec, ghost.header.stamp.nanosec) == (0, 7)
    np.testing.assert_array_equal(points(ghost), FIGURE.chain)


def test_an_empty_part_is_a_marker_without_points():
    kinds = markers(arm_markers(ArmFigure(FIGURE.chain, np.zeros((0, 3))), 0, 1.0))
    assert len(kinds["motors"].points) == 0 and len(kinds["links"].points) == 3


# --- an arm with solids (a URDF's visuals) -----------------------------------------------------------------

MARKER = store.types["visualization_msgs/msg/Marker"]
TURN = (0.0, np.sin(0.15), 0.0, np.cos(0.15))                       # 0.3 rad about y
SOLIDS = (Shape("box", (0.5, 0.0, 0.1), TURN, (1.0, 0.1, 0.2), (0.2, 0.4, 0.8, 1.0)),
          Shape("cylinder", (0.0, 0.0, 0.4), (0.0, 0.0, 0.0, 1.0), (0.04, 0.04, 0.8), (0.5, 0.5, 0.55, 0.5)),
          Shape("sphere", (0.0, 0.2, 0.8), (0.0, 0.0, 0.0, 1.0), (0.1, 0.1, 0.1)),
          Shape("mesh", (1.0, 2.0, 3.0), TURN, (0.001, 0.002, 0.003), None, "file:///meshes/link%201.stl"),
          Shape("mesh", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), (1.0, 1.0, 1.0), (0.9, 0.3, 0.1, 1.0),
                "file:///meshes/hand.dae"))
DRESSED = ArmFigure(chain=[[0, 0, 0], [0.3, 0, 0.7], [0.9, 0, 1.1], [1.2, 0, 1.0]], motors=[[0, 0, 0]],
                    shapes=SOLIDS, sticks=(0, 2))


def solids(raw):
    msg = store.deserialize_cdr(raw, ARRAY)
    assert bytes(store.serialize_cdr(msg, ARRAY)) == raw       # byte for byte
    return [m for m in msg.markers if m.ns == "shapes"]


def test_the_marker_types_of_the_solids_are_visualization_msgs_own():
    assert marker_cdr.SHAPE_TYPES == {"box": MARKER.CUBE, "cylinder": MARKER.CYLINDER, "sphere": MARKER.SPHERE,
                                      "mesh": MARKER.MESH_RESOURCE}
    assert (marker_cdr.LINE_STRIP, marker_cdr.LINE_LIST, marker_cdr.SPHERE_LIST) == \
        (MARKER.LINE_STRIP, MARKER.LINE_LIST, MARKER.SPHERE_LIST)


def test_each_solid_is_a_marker_of_its_type_at_its_pose_with_its_scale_and_colour():
    found = solids(arm_markers(DRESSED, 3_000_000_001, size=1.0))
    assert [m.id for m in found] == [0, 1, 2, 3, 4]                 # one id each, stable from frame to frame
    assert [m.type for m in found] == [MARKER.CUBE, MARKER.CYLINDER, MARKER.SPHERE, MARKER.MESH_RESOURCE,
                                       MARKER.MESH_RESOURCE]
    for marker, shape in zip(found, SOLIDS):
        p, o, s = marker.pose.position, marker.pose.orientation, marker.scale
        assert (p.x, p.y, p.z) == shape.position and (o.x, o.y, o.z, o.w) == shape.orientation
        assert (s.x, s.y, s.z) == shape.scale
        assert (marker.header.stamp.sec, marker.header.stamp.nanosec) == (3, 1)
        assert marker.header.frame_id == "world" and marker.action == MARKER.ADD and len(marker.points) == 0
        assert (marker.lifetime.sec, marker.lifetime.nanosec, marker.frame_locked) == (0, 0, False)
    colours = [(m.color.r, m.color.g, m.color.b, m.color.a) for m in found]
    assert colours[0] == pytest.approx((0.2, 0.4, 0.8, 1.0)) and colours[1] == pytest.approx((0.5, 0.5, 0.55, 0.5))
    assert colours[2] == pytest.approx((0.55, 0.6, 0.68, 1.0))      # a solid without a colour: the links' grey
    assert colours[4] == pytest.approx((0.9, 0.3, 0.1, 1.0))


def test_a_mesh_names_its_file_and_keeps_its_own_materials_only_without_a_colour():
    found = solids(arm_markers(DRESSED, 0, size=1.0))
    assert [m.mesh_resource for m in found] == ["", "", "", "file:///meshes/link%201.stl", "file:///meshes/hand.dae"]
    assert [m.mesh_use_embedded_materials for m in found] == [False, False, False, True, False]
    own = found[3].color
    assert (own.r, own.g, own.b, own.a) == (0.0, 0.0, 0.0, 0.0)     # RViz and Foxglove: the file's colours


def test_with_solids_only_the_sticks_are_drawn_as_a_line_list_of_their_ends():
    kinds = markers(arm_markers(DRESSED, 0, size=2.0))
    assert list(kinds) == ["links", "motors", "shapes"]             # the namespaces; "shapes" holds five markers
    links = kinds["links"]
    assert links.type == LINE_LIST and links.scale.x == pytest.approx(0.06)
    chain = DRESSED.chain
    np.testing.assert_array_equal(points(links), [chain[0], chain[1], chain[2], chain[3]])
    one = ArmFigure(DRESSED.chain, DRESSED.motors, shapes=SOLIDS, sticks=(1,))
    np.testing.assert_array_equal(points(markers(arm_markers(one, 0, 1.0))["links"]), [chain[1], chain[2]])
    bare_none = ArmFigure(DRESSED.chain, DRESSED.motors, shapes=SOLIDS, sticks=())
    links = markers(arm_markers(bare_none, 0, 1.0))["links"]
    assert links.type == LINE_LIST and len(links.points) == 0


def test_the_ghost_of_an_arm_with_solids_is_still_its_whole_chain():
    (ghost,) = markers(ghost_markers(DRESSED, 0, size=2.0)).values()
    assert ghost.type == LINE_STRIP and ghost.scale.x == pytest.approx(0.06)    # as wide as the links
    np.testing.assert_array_equal(points(ghost), DRESSED.chain)


def test_every_field_a_marker_does_not_use_is_empty():
    msg = store.deserialize_cdr(arm_markers(DRESSED, 5, size=1.0), ARRAY)
    for m in msg.markers:
        assert m.texture_resource == "" and m.texture.format == "" and len(m.texture.data) == 0, m.ns
        assert (m.texture.header.stamp.sec, m.texture.header.stamp.nanosec, m.texture.header.frame_id) == (0, 0, ""), m.ns
        assert len(m.colors) == 0 and len(m.uv_coordinates) == 0 and m.text == "", m.ns
        assert m.mesh_file.filename == "" and len(m.mesh_file.data) == 0, m.ns
