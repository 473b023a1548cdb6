"""The nodes' own CDR equals a reference serialiser byte for byte, and reads back what was written."""
import numpy as np
import pytest

from arm_common import cdr

rosbags_typesys = pytest.importorskip("rosbags.typesys")
store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
T = store.types


def header(t_ns, frame_id=""):
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
                                    frame_id=frame_id)


def reference_joint_state(t_ns, names, pos, vel, eff, frame_id="", little_endian=True):
    msg = T["sensor_msgs/msg/JointState"](header=header(t_ns, frame_id), name=list(names),
                                          position=np.array(pos, float), velocity=np.array(vel, float),
                                          effort=np.array(eff, float))
    return bytes(store.serialize_cdr(msg, "sensor_msgs/msg/JointState", little_endian=little_endian))


def reference_trajectory(t_ns, names, pos, vel, acc, eff, points=1):
    point = T["trajectory_msgs/msg/JointTrajectoryPoint"](
        positions=np.array(pos, float), velocities=np.array(vel, float), accelerations=np.array(acc, float),
        effort=np.array(eff, float), time_from_start=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0))
    msg = T["trajectory_msgs/msg/JointTrajectory"](header=header(t_ns), joint_names=list(names),
                                                   points=[point] * points)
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


def test_a_header_with_a_frame_id_reads_the_same():
    # Our nodes send an empty frame_id; a message from another tool may not.
    raw = reference_joint_state(4_000_000_002, ("j1", "j2"), [1.0, 2.0], [], [3.0], frame_id="world")
    got = cdr.joint_state_reader()(raw)
    assert got.stamp_ns == 4_000_000_002 and got.name == ("j1", "j2")
    assert np.array_equal(got.position, [1.0, 2.0]) and got.velocity.size == 0 and np.array_equal(got.effort, [3.0])


def outcome(read, data):
    """What a reader makes of `data`: its fields as comparable values, or the ValueError it rejects it with.
    A copy of the bytes is read, so no reader is handed another's decoding of the same object."""
    try:
        m = read(bytes(bytearray(data)))
    except ValueError as err:
        return "rejected", str(err)
    return tuple(v.tobytes() if isinstance(v, np.ndarray) else v for v in m._asdict().values())


# Equal lengths, arrays split differently: (1, 0, 2), (2, 0, 1), (0, 1, 1) ... all give 76 bytes with two names.
SPLITS = [(p, v, e) for p in range(4) for v in range(4) for e in range(4)]


def test_a_warm_reader_reads_any_bytes_as_a_fresh_one_does():
    """The layout cache only saves work: every message of every split, and every one-byte corruption of a
    message whose layout it knows, reads (or is rejected) exactly as a reader that has seen nothing."""
    warm = cdr.joint_state_reader()
    messages = [cdr.encode_joint_state(k, ("a", "b"), *(np.arange(n) + 10.0 * k for n in split))
                for k, split in enumerate(SPLITS)]
    for data in messages + messages[::-1]:
        assert outcome(warm, data) == outcome(cdr.joint_state_reader(), data)
    for data in (messages[SPLITS.index(split)] for split in ((0, 1, 1), (3, 3, 3))):
        for i in range(len(data)):
            for flip in (0x01, 0xFF):
                bad = data[:i] + bytes([data[i] ^ flip]) + data[i + 1:]
                assert outcome(warm, bad) == outcome(cdr.joint_state_reader(), bad), f"byte {i} ^ {flip:#x}"
    traj = cdr.encode_trajectory(3, ("q1", "q2"), [1.0, 2.0], [3.0, 4.0])
    warm_traj = cdr.trajectory_reader()
    warm_traj(traj)
    for i in range(len(traj)):
        bad = traj[:i] + bytes([traj[i] ^ 0x01]) + traj[i + 1:]
        assert outcome(warm_traj, bad) == outcome(cdr.trajectory_reader(), bad), f"byte {i}"


def test_a_layout_is_found_once_then_recognised():
    found = []

    def layout_of(data):
        found.append(len(data))
        return cdr.joint_state_layout(data)

    read = cdr.Reader(layout_of, cdr.JointStateData)
    for k in range(50):    # one layout, every stamp and value new
        got = read(cdr.encode_joint_state(10**9 * k + k, ("m1", "m2"), [k, -k], [0.5 * k, 1.5], [2.0 * k, 3.0]))
        assert got.stamp_ns == 10**9 * k + k and np.array_equal(got.effort, [2.0 * k, 3.0])
    assert len(found) == 1


@pytest.mark.parametrize("counts", [(2, 3, 4), (0, 5, 1), (3, 0, 0), (0, 0, 0)])
def test_a_writer_of_one_flat_array_writes_what_the_reference_serialiser_does(counts):
    """JointStateWriter: position, velocity and effort back to back in one array (unequal lengths, so that no
    split can stand in for another)."""
    names = tuple(f"n{i}" for i in range(max(counts)))
    flat = np.random.default_rng(sum(counts)).normal(size=sum(counts))
    pos, vel, eff = np.split(flat, np.cumsum(counts)[:2])
    ours = cdr.JointStateWriter(names, counts)(3_000_000_007, flat)
    assert ours == reference_joint_state(3_000_000_007, names, pos, vel, eff)
    assert ours == cdr.encode_joint_state(3_000_000_007, names, pos, vel, eff)


def test_a_writer_refuses_a_flat_array_of_another_length():
    write = cdr.JointStateWriter(("a", "b"), (2, 2, 1))
    with pytest.raises(ValueError) as err:
        write(0, np.zeros(4))
    assert str(err.value) == "expected 5 values, got 4"


def test_a_reader_keeps_at_most_16_layouts_of_one_length():
    """A topic whose layout keeps changing (names of one length) is parsed afresh, not cached without end."""
    parsed = []

    def layout_of(data):
        parsed.append(data)
        return cdr.joint_state_layout(data)

    read = cdr.Reader(layout_of, cdr.JointStateData)
    messages = [cdr.encode_joint_state(0, (f"j{i:02d}",), [float(i)]) for i in range(cdr.LayoutCache.LIMIT + 1)]
    assert len({len(m) for m in messages}) == 1 and cdr.LayoutCache.LIMIT == 16
    for i, data in enumerate(messages):
        assert read(data).name == (f"j{i:02d}",)
    assert len(parsed) == 17
    read(messages[15])
    assert len(parsed) == 17    # the 16th layout is kept
    read(messages[16])
    assert len(parsed) == 18    # the 17th is not: parsed again


def test_readers_of_one_bytes_object_share_its_decoding_and_a_copy_is_decoded_again():
    # A container hands every reader of a topic the publisher's bytes object (arm_common.intra_process).
    data = cdr.encode_joint_state(7, ("j1", "j2"), [1.0, 2.0])
    first, second = cdr.joint_state_reader(), cdr.joint_state_reader()
    shared = first(data)
    assert second(data) is shared
    copy = second(bytes(bytearray(data)))
    assert copy is not shared and copy.stamp_ns == 7 and np.array_equal(copy.position, [1.0, 2.0])
    assert second(cdr.encode_joint_state(8, ("j1", "j2"), [1.0, 2.0])).stamp_ns == 8


def test_what_a_reader_returns_cannot_be_changed():
    # Layouts are shared by every later message of the cache; the arrays are views of the received bytes.
    cache = cdr.LayoutCache(cdr.joint_state_layout)
    data = cdr.encode_joint_state(1, ("j1",), [1.0])
    with pytest.raises(AttributeError):
        cache.layout(data).length = 0
    js = cdr.joint_state_reader()(data)
    tr = cdr.trajectory_reader()(cdr.encode_trajectory(1, ("j1",), [1.0]))
    for msg, field in ((js, "name"), (tr, "joint_names")):
        with pytest.raises(AttributeError):
            setattr(msg, field, ("other",))
    with pytest.raises(ValueError):
        js.position[0] = 2.0


def test_rejections_say_what_is_wrong():
    with pytest.raises(ValueError) as err:
        cdr.stamp_of(cdr.ENCAPSULATION + b"\x07")
    assert str(err.value) == "malformed CDR (5 bytes): no stamp"
    big_endian = reference_joint_state(1, ("j1",), [1.0], [], [], little_endian=False)
    with pytest.raises(ValueError) as err:
        cdr.joint_state_reader()(big_endian)
    assert str(err.value) == "not little-endian CDR (encapsulation 00 00, expected 00 01)"
    parameter_list = b"\x00\x03" + reference_joint_state(1, ("j1",), [1.0], [], [])[2:]
    with pytest.raises(ValueError) as err:   # PL_CDR_LE: the same bytes would be misread as plain CDR
        cdr.joint_state_reader()(parameter_list)
    assert str(err.value) == "not little-endian CDR (encapsulation 00 03, expected 00 01)"
    with pytest.raises(ValueError) as err:   # nothing at all: the message says so rather than show no bytes
        cdr.joint_state_reader()(b"")
    assert str(err.value) == "not little-endian CDR (encapsulation missing, expected 00 01)"
    two_points = reference_trajectory(1, ("q1",), [1.0], [], [], [], points=2)
    with pytest.raises(ValueError) as err:
        cdr.trajectory_reader()(two_points)
    assert str(err.value) == "expected a one-point JointTrajectory"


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
    with pytest.raises(ValueError, match=rf"^malformed CDR \({len(whole[:cut])} bytes\): "):
        cdr.joint_state_reader()(whole[:cut])


def test_a_cut_in_the_last_array_is_named():
    # The only cut no later field notices: the effort array ends the message.
    whole = cdr.encode_joint_state(1, ("link1", "link2"), [1.0, 2.0], [3.0, 4.0], [5.0, 6.0])
    with pytest.raises(ValueError) as err:
        cdr.joint_state_reader()(whole[:-8])
    assert str(err.value) == f"malformed CDR ({len(whole) - 8} bytes): an array runs past the end"
