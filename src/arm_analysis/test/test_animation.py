"""The arm's animation (arm_analysis.animation) from the markers the sim writes (arm_sim.marker_cdr, the oracle):
the frames it finds, the view it fits, what each frame shows, and the GIF it writes."""
import numpy as np
import pytest
from matplotlib.colors import to_rgba

pytest.importorskip("mcap")

from arm_analysis import animation, report_writer  # noqa: E402
from arm_common.arm_figure import ArmFigure  # noqa: E402
from arm_recording.bag_reader import read_bag  # noqa: E402
from arm_recording.bag_writer import BagWriter  # noqa: E402
from arm_recording.qos_profiles import qos_profiles_yaml  # noqa: E402
from arm_sim import marker_cdr  # noqa: E402

TYPE = "visualization_msgs/msg/MarkerArray"


def planar_figure(k: int) -> ArmFigure:
    """A two-link arm in the x-z plane at step k, with two motors and their rotor marks."""
    chain = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, -0.1 * k], [1.0, 0.0, -0.2 * k]])
    motors = chain[:2]
    return ArmFigure(chain=chain, motors=motors, rotor_marks=motors + [0.05, 0.0, 0.0])


def spatial_figure(k: int) -> ArmFigure:
    chain = np.array([[0.0, 0.0, 0.0], [0.3, 0.2 + 0.1 * k, 0.4], [0.6, -0.2, 0.9]])
    return ArmFigure(chain=chain, motors=chain[:1], rotor_marks=None)


def write_markers(bag_dir, figures, ghosts=(), lone_ghost=None, size=1.0):
    """A bag of /arm/markers as the sim writes it: the arm at each figure's stamp, the ghost at some of them."""
    with BagWriter(bag_dir) as writer:
        writer.add_topic("/arm/markers", TYPE, qos_profiles_yaml())
        for k, figure in enumerate(figures):
            writer.write("/arm/markers", marker_cdr.arm_markers(figure, k * 10_000_000, size), k, k)
            if k in ghosts:
                writer.write("/arm/markers", marker_cdr.ghost_markers(figure, k * 10_000_000, size), k, k)
        if lone_ghost is not None:    # a ghost at a stamp without an arm frame
            writer.write("/arm/markers", marker_cdr.ghost_markers(figures[0], lone_ghost, size), 99, 99)
    return bag_dir


def test_each_arm_frame_is_found_with_the_ghost_of_its_stamp(tmp_path):
    figures = [planar_figure(k) for k in range(4)]
    bag = write_markers(tmp_path / "run", figures, ghosts={1, 3}, lone_ghost=55_000_000)
    frames = animation.marker_frames(read_bag(bag, topics=["/arm/markers"]))
    assert [t for t, _ in frames] == pytest.approx([0.0, 0.01, 0.02, 0.03])   # the lone ghost makes no frame
    for k, (_, frame) in enumerate(frames):
        assert set(frame) == {"links", "motors", "rotor_marks"} | ({"reference"} if k in (1, 3) else set())
        np.testing.assert_allclose(frame["links"], figures[k].chain)
        np.testing.assert_allclose(frame["motors"], figures[k].motors)
        np.testing.assert_allclose(frame["rotor_marks"][1::2], figures[k].rotor_marks)
        if k in (1, 3):
            np.testing.assert_allclose(frame["reference"], figures[k].chain)


def test_the_first_marker_of_a_namespace_and_stamp_is_kept():
    from types import SimpleNamespace as N
    stamp = N(sec=1, nanosec=500)

    def marker(ns, x):
        return N(header=N(stamp=stamp), ns=ns, points=[N(x=x, y=0.0, z=0.0)])
    bag = N(messages={"/arm/markers": [(0, N(markers=[marker("links", 1.0), marker("links", 2.0)])),
                                       (1, N(markers=[marker("links", 3.0)]))]})
    ((t, frame),) = animation.marker_frames(bag)
    assert t == pytest.approx(1.0000005, abs=1e-12) and frame["links"].tolist() == [[1.0, 0.0, 0.0]]
    assert animation.marker_frames(N(messages={})) == []


def test_at_most_max_frames_are_kept_evenly_spaced_from_the_first():
    assert animation.evenly_spaced(list(range(10)), 5) == [0, 2, 4, 6, 8]
    assert animation.evenly_spaced(list(range(11)), 5) == [0, 3, 6, 9]
    assert animation.evenly_spaced(list(range(3)), 5) == [0, 1, 2]
    assert animation.evenly_spaced([], 5) == []


def test_rotor_marks_are_pairs_broken_by_nan_rows():
    marks = np.arange(12.0).reshape(4, 3)
    lines = animation.rotor_lines(marks)
    assert lines.shape == (5, 3) and np.isnan(lines[2]).all()
    np.testing.assert_array_equal(lines[[0, 1, 3, 4]], marks)
    assert animation.rotor_lines(np.zeros((0, 3))).shape == (0, 3)
    three = animation.rotor_lines(np.arange(18.0).reshape(6, 3))
    assert three.shape == (8, 3) and np.isnan(three[[2, 5]]).all() and not np.isnan(three[[0, 1, 3, 4, 6, 7]]).any()


def drawing(frames):
    return animation.ArmDrawing(report_writer.figure(figsize=(5, 5)), frames)


def test_a_planar_arm_is_drawn_in_its_x_z_plane_fitted_to_every_frame():
    frames = [(0.1 * k, {"links": planar_figure(k).chain, "motors": planar_figure(k).motors}) for k in range(3)]
    d = drawing(frames)
    assert d.planar and d.ax.name == "rectilinear" and d.ax.get_aspect() == 1.0
    # x spans 0..1, z spans -0.4..0: the margin is a tenth of the larger extent.
    assert d.ax.get_xlim() == pytest.approx((-0.1, 1.1)) and d.ax.get_ylim() == pytest.approx((-0.5, 0.1))
    assert (d.ax.get_xlabel(), d.ax.get_ylabel()) == ("x [m]", "z [m]")
    d.draw(2)
    x, z = d.lines["links"].get_data()
    np.testing.assert_allclose(np.column_stack([x, z]), frames[2][1]["links"][:, [0, 2]])
    assert d.title.get_text() == "t = 0.20 s"
    assert len(d.lines["reference"].get_xdata()) == 0 and len(d.lines["rotor_marks"].get_xdata()) == 0


def test_an_arm_that_leaves_its_plane_is_drawn_in_3d():
    frames = [(0.0, {"links": spatial_figure(k).chain, "motors": spatial_figure(k).motors,
                     "reference": spatial_figure(k + 1).chain}) for k in range(2)]
    d = drawing(frames)
    assert not d.planar and d.ax.name == "3d"
    # z spans 0..0.9 (the largest extent), y -0.2..0.4 (the ghost of step 2 included).
    assert d.ax.get_zlim() == pytest.approx((-0.09, 0.99)) and d.ax.get_ylim() == pytest.approx((-0.29, 0.49))
    d.draw(1)
    x, y, z = d.lines["reference"].get_data_3d()
    np.testing.assert_allclose(np.column_stack([x, y, z]), frames[1][1]["reference"])


@pytest.mark.parametrize("y, planar", [(0.0, True), (-0.9e-9, True), (1e-9, False), (1.5e-9, False)])
def test_an_arm_is_planar_when_every_point_is_within_a_nanometre_of_y_0(y, planar):
    chain = planar_figure(1).chain + [0.0, y, 0.0]
    assert drawing([(0.0, {"links": chain})]).planar is planar


def test_the_title_is_empty_until_a_frame_is_drawn_and_rotor_marks_are_broken_pairs():
    figure = planar_figure(1)
    d = drawing([(0.5, {"links": figure.chain, "motors": figure.motors,
                        "rotor_marks": np.vstack([figure.motors[0], figure.rotor_marks[0],
                                                  figure.motors[1], figure.rotor_marks[1]])})])
    assert d.title.get_text() == ""
    d.draw(0)
    x, _ = d.lines["rotor_marks"].get_data()
    assert len(x) == 5 and np.isnan(x[2])


def test_a_single_point_still_gets_a_view():
    d = drawing([(0.0, {"links": np.array([[0.2, 0.0, 0.3]])})])
    assert d.ax.get_xlim() == pytest.approx((0.2 - 1e-4, 0.2 + 1e-4))


def test_each_part_looks_like_the_sims_marker_of_it():
    """Colours near the sim's own (arm_sim.marker_cdr), the ghost translucent and as wide as the links, the rotor
    marks thinner than the links, the motors dots without a line; only the arm and its ghost in the legend."""
    d = drawing([(0.0, {"links": planar_figure(1).chain})])
    sim = {"links": marker_cdr.LINK_COLOR, "motors": marker_cdr.MOTOR_COLOR, "rotor_marks": marker_cdr.MARK_COLOR,
           "reference": marker_cdr.GHOST_COLOR}
    for ns, line in d.lines.items():
        assert np.allclose(to_rgba(line.get_color())[:3], sim[ns][:3], atol=0.2), ns
    ghost, links = d.lines["reference"], d.lines["links"]
    assert ghost.get_alpha() == pytest.approx(marker_cdr.GHOST_COLOR[3], abs=0.1) and links.get_alpha() is None
    assert ghost.get_linewidth() == links.get_linewidth() > d.lines["rotor_marks"].get_linewidth()
    assert d.lines["motors"].get_marker() == "o" and d.lines["motors"].get_linestyle() == "None"
    assert d.lines["motors"].get_markersize() > links.get_linewidth()
    assert [t.get_text() for t in d.ax.get_legend().get_texts()] == ["reference", "arm"]


def test_the_gif_has_a_frame_per_kept_marker_frame(tmp_path):
    from PIL import Image
    bag = write_markers(tmp_path / "run", [planar_figure(k) for k in range(7)], ghosts={0})
    gif = animation.write_animation(bag, tmp_path / "out" / "arm.gif", max_frames=3, fps=10)
    assert gif == tmp_path / "out" / "arm.gif"
    with Image.open(gif) as image:
        assert image.n_frames == 3 and image.size == (500, 500)     # 5 in at 100 dpi
        assert image.info["duration"] == 100                        # 10 frames a second
    deeper = tmp_path / "a" / "b" / "arm.gif"          # its folders made; written again, replaced
    assert animation.write_animation(bag, deeper, max_frames=2) == deeper
    assert animation.write_animation(bag, deeper, max_frames=2) == deeper and deeper.stat().st_size > 1000
    assert animation.write_animation(write_markers(tmp_path / "empty", []), tmp_path / "none.gif") is None
    assert not (tmp_path / "none.gif").exists()
