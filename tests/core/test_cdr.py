"""The nodes' own CDR equals a reference serialiser byte for byte, and reads back what was written."""
import numpy as np
import pytest

from arm_common import cdr

rosbags_typesys = pytest.importorskip("rosbags.typesys")
store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
T = store.types


def header(t_ns):
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
                                    frame_id="")


def reference_joint_state(t_ns, names, pos, vel, eff):
    msg = T["sensor_msgs/msg/JointState"](header=header(t_ns), name=list(names), position=np.array(pos, float),
                                          velocity=np.array(vel, float), effort=np.array(eff, float))
    return bytes(store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


def reference_trajectory(t_ns, names, pos, vel, acc, eff):
    point = T["trajectory_msgs/msg/JointTrajectoryPoint"](
        positions=np.array(pos, float), velocities=np.array(vel, float), accelerations=np.array(acc, float),
        effort=np.array(eff, float), time_from_start=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0))
    msg = T["trajectory_msgs/msg/JointTrajectory"](header=header(t_ns), joint_names=list(names), points=[point])
    return bytes(store.serialize_cdr(msg, "trajectory_msgs/msg/JointTrajectory"))


# Name lengths that exercise every string padding; arrays full, partly empty and all empty.
CASES = [(("link1", "link2", "motor1", "motor2"), (4, 4, 4)),
         (("a", "bb", "ccc", "dddd", "eeeee"), (5, 0, 5)),
         (("current/motor1", "current/motor2"), (0, 0, 2)),
         (("x",), (0, 0, 0)),
         ((), (0, 0, 0))]


@pytest.mark.parametrize("names,counts", CASES)
def test_joint_state_bytes_equal_the_reference_serialiser(names, counts):
    rng = np.random.default_rng(len(names))
    pos, vel, eff = (rng.normal(size=n) for n in counts)
    t_ns = 12_345_678_901
    ours = cdr.encode_joint_state(t_ns, names, pos, vel, eff)
    assert ours == reference_joint_state(t_ns, names, pos, vel, eff)
    back = cdr.joint_state_reader()(ours)
    assert back.stamp_ns == t_ns and back.name == names
    for got, want in zip((back.position, back.velocity, back.effort), (pos, vel, eff)):
        assert np.array_equal(got, want)


@pytest.mark.parametrize("names,counts", [(("link1", "link2", "motor1", "motor2"), (4, 4, 4, 0)),
                                          (("q1", "q2", "q3"), (3, 3, 3, 3))])
def test_trajectory_bytes_equal_the_reference_serialiser(names, counts):
    rng = np.random.default_rng(7)
    arrays = [rng.normal(size=n) for n in counts]
    ours = cdr.encode_trajectory(2_000_000, names, *arrays)
    assert ours == reference_trajectory(2_000_000, names, *arrays)
    back = cdr.trajectory_reader()(ours)
    assert back.stamp_ns == 2_000_000 and back.joint_names == names
    for got, want in zip((back.positions, back.velocities, back.accelerations, back.effort), arrays):
        assert np.array_equal(got, want)


def test_clock_bytes_and_stamp():
    msg = T["rosgraph_msgs/msg/Clock"](clock=T["builtin_interfaces/msg/Time"](sec=3, nanosec=5))
    assert cdr.encode_clock(3_000_000_005) == bytes(store.serialize_cdr(msg, "rosgraph_msgs/msg/Clock"))
    assert cdr.stamp_of(cdr.encode_clock(3_000_000_005)) == 3_000_000_005


def test_a_reader_tells_layouts_of_equal_length_apart():
    read = cdr.joint_state_reader()
    first = cdr.encode_joint_state(1, ("ab", "cd"), [1.0, 2.0])
    swapped = cdr.encode_joint_state(2, ("cd", "ab"), [3.0, 4.0])     # same length, other names
    assert len(first) == len(swapped)
    assert read(first).name == ("ab", "cd")
    got = read(swapped)
    assert got.name == ("cd", "ab") and np.array_equal(got.position, [3.0, 4.0])
    assert read(first).name == ("ab", "cd")   # both layouts stay known


def test_a_message_from_another_serialiser_reads_the_same():
    raw = reference_joint_state(9, ("m1", "m2"), [], [], [0.5, -0.25])
    got = cdr.joint_state_reader()(raw)
    assert got.stamp_ns == 9 and got.name == ("m1", "m2") and np.array_equal(got.effort, [0.5, -0.25])
    assert got.position.size == 0


def test_rclpy_reads_our_bytes_as_the_standard_message():
    serialization = pytest.importorskip("rclpy.serialization")
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory
    js = serialization.deserialize_message(cdr.encode_joint_state(7_000_000_001, ("j1", "j2"), [1, 2], [3, 4]),
                                           JointState)
    assert (js.header.stamp.sec, js.header.stamp.nanosec) == (7, 1)
    assert list(js.name) == ["j1", "j2"] and list(js.position) == [1, 2] and list(js.velocity) == [3, 4]
    assert len(js.effort) == 0
    tr = serialization.deserialize_message(cdr.encode_trajectory(5, ("j1",), [1.5], [2.5], [3.5]), JointTrajectory)
    assert list(tr.joint_names) == ["j1"] and len(tr.points) == 1
    assert list(tr.points[0].positions) == [1.5] and list(tr.points[0].accelerations) == [3.5]


@pytest.mark.parametrize("cut", [3, 10, 30, -4])
def test_truncated_bytes_are_a_value_error_not_a_crash(cut):
    whole = cdr.encode_joint_state(1, ("link1", "link2"), [1.0, 2.0], [3.0, 4.0])
    with pytest.raises(ValueError, match="malformed CDR"):
        cdr.joint_state_reader()(whole[:cut])
