"""The sim's 3D view (arm_sim.display_publisher) on an rclpy node in this process: the arm at every shown step,
its reference's ghost and the tracking error once the reference of that stamp arrives, read back over DDS."""
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rosbags.typesys import Stores, get_typestore  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from arm_common import cdr, messages, system  # noqa: E402
from arm_common.parameters import validate  # noqa: E402
from arm_sim.display_publisher import DisplayPublisher  # noqa: E402
from arm_sim.parameters import sim_schema  # noqa: E402

STORE = get_typestore(Stores.ROS2_JAZZY)
read_state = cdr.joint_state_reader()
TS_NS = 10_000_000


def flex1(**values):
    c = validate(sim_schema("flex1"), {"system": "flex1", "Ts": 0.01, "display_hz": 50.0, **values})
    return system.get("flex1"), c


@pytest.fixture
def view(ros_context, probe_for):
    """(the display of flex1 at 50 Hz on a node of its own, the probe listening to its topics, figure_of)"""
    import rclpy
    arm, c = flex1()
    plant = arm.make_plant(c)
    node = rclpy.create_node("sim", context=ros_context)
    display = DisplayPublisher.for_sim(node, arm, c, plant)
    probe = probe_for(node)
    for msg_type, topic in ((MarkerArray, "/arm/markers"), (JointState, "/arm/tracking_error"),
                            (JointState, "/arm/applied_current")):
        sub = probe.listen(msg_type, topic)
        probe.spin_until(lambda: sub.get_publisher_count() > 0, what=f"the writer of {topic}")
    return display, probe, arm.figure_function(c)


def markers(raw):
    return {m.ns: m for m in STORE.deserialize_cdr(raw, "visualization_msgs/msg/MarkerArray").markers}


def chain(marker):
    return [[p.x, p.y, p.z] for p in marker.points]


def test_a_shown_state_draws_the_arm_and_its_applied_current(view):
    display, probe, figure_of = view
    assert display.every == 2 and display.ts_ns == TS_NS
    x = np.array([0.3, 0.0, 0.35, 0.0])
    display.on_state(2, x, np.array([1.5]))
    probe.spin_until(lambda: probe.got["/arm/markers"] and probe.got["/arm/applied_current"], what="the frame")
    arm = markers(probe.got["/arm/markers"][0])
    assert list(arm) == ["links", "motors", "rotor_marks"]
    np.testing.assert_array_equal(chain(arm["links"]), figure_of([0.3, 0.35]).chain)
    assert (arm["links"].header.stamp.sec, arm["links"].header.stamp.nanosec) == (0, 2 * TS_NS)
    current = read_state(probe.got["/arm/applied_current"][0])
    assert current.stamp_ns == 2 * TS_NS and current.name == ("motor",) and current.effort.tolist() == [1.5]
    assert probe.got["/arm/tracking_error"] == []                 # no reference yet


def test_the_lines_are_scaled_by_the_arms_reach_at_its_initial_state(view):
    display, probe, figure_of = view
    assert display.size == figure_of([0.0, 0.0]).reach == pytest.approx(0.6)       # hanging: 2 L
    display.on_state(0, np.zeros(4), None)
    probe.spin_until(lambda: probe.got["/arm/markers"] and probe.got["/arm/applied_current"], what="the frame")
    assert markers(probe.got["/arm/markers"][0])["links"].scale.x == pytest.approx(0.03 * 0.6)
    assert read_state(probe.got["/arm/applied_current"][0]).effort.tolist() == [0.0]   # no current given: zero


def test_a_step_between_frames_and_a_re_sent_state_draw_nothing(view):
    display, probe, _ = view
    display.on_state(0, np.zeros(4), None)
    display.on_state(1, np.ones(4), None)                          # not a shown step
    display.on_state(0, np.zeros(4), None)                         # the state re-sent
    display.on_state(2, np.ones(4), None)
    probe.spin_until(lambda: len(probe.got["/arm/applied_current"]) == 2, what="two frames")
    probe.spin_for(0.1)
    assert [read_state(r).stamp_ns for r in probe.got["/arm/applied_current"]] == [0, 2 * TS_NS]
    assert len(probe.got["/arm/markers"]) == 2


def test_the_reference_of_a_shown_stamp_adds_its_ghost_and_the_tracking_error(view):
    display, probe, figure_of = view
    reference = messages.reference_message(4 * TS_NS, ("link", "motor"), [1.0, 0.5, 1.25, -0.5], [0.5, 0.0, -0.5, 0.0])
    probe.publish(JointTrajectory, "/arm/reference", reference)    # sent ahead of its state
    probe.spin_for(0.1)
    assert probe.got["/arm/markers"] == []
    display.on_state(4, np.array([0.75, 1.0, 1.0, 0.0]), np.array([0.2]))
    probe.spin_until(lambda: len(probe.got["/arm/markers"]) == 2 and probe.got["/arm/tracking_error"],
                     what="the ghost")
    ghost = markers(probe.got["/arm/markers"][1])
    assert list(ghost) == ["reference"]
    np.testing.assert_array_equal(chain(ghost["reference"]), figure_of([1.0, 1.25]).chain)
    error = read_state(probe.got["/arm/tracking_error"][0])
    assert error.stamp_ns == 4 * TS_NS and error.name == ("link", "motor")
    assert error.position.tolist() == [-0.25, -0.25] and error.velocity.tolist() == [0.5, 0.5]   # x − x̃


def test_references_of_steps_not_shown_and_malformed_ones_are_skipped(view):
    display, probe, _ = view
    for stamp in (3 * TS_NS, 4 * TS_NS + 1):                       # a step between frames, off the grid
        probe.publish(JointTrajectory, "/arm/reference",
                      messages.reference_message(stamp, ("link", "motor"), [0.0] * 4, [0.0] * 4))
    probe.publish(JointTrajectory, "/arm/reference", cdr.ENCAPSULATION + b"\x01\x02")
    probe.spin_for(0.2)
    assert display.pairing.references == {}
    display.on_state(4, np.zeros(4), None)
    probe.spin_until(lambda: probe.got["/arm/markers"], what="the frame")
    probe.spin_for(0.1)
    assert len(probe.got["/arm/markers"]) == 1 and probe.got["/arm/tracking_error"] == []


def test_no_view_without_a_rate_or_without_a_geometry(ros_context):
    import rclpy
    node = rclpy.create_node("sim", context=ros_context)
    arm, c = flex1(display_hz=0.0)
    assert DisplayPublisher.for_sim(node, arm, c, arm.make_plant(c)) is None
    arm, c = flex1()
    assert DisplayPublisher.for_sim(node, replace(arm, geometry=""), c, arm.make_plant(c)) is None
    assert [p.topic_name for p in node.publishers if p.topic_name.startswith("/arm/")] == []
    node.destroy_node()
