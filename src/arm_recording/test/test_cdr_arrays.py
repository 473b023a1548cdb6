"""Raw-CDR time series equal what a CDR deserialiser reads, for shared and for changing layouts."""
import numpy as np
import pytest

from arm_recording import cdr_arrays

rosbags_typesys = pytest.importorskip("rosbags.typesys")
store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
JointState = store.types["sensor_msgs/msg/JointState"]
JointTrajectory = store.types["trajectory_msgs/msg/JointTrajectory"]
JointTrajectoryPoint = store.types["trajectory_msgs/msg/JointTrajectoryPoint"]
Header = store.types["std_msgs/msg/Header"]
Time = store.types["builtin_interfaces/msg/Time"]
Duration = store.types["builtin_interfaces/msg/Duration"]


def joint_state(t_ns, names, pos, vel, eff, frame=""):
    msg = JointState(header=Header(stamp=Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id=frame),
                     name=list(names), position=np.array(pos, float), velocity=np.array(vel, float),
                     effort=np.array(eff, float))
    return bytes(store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


def test_shared_layout_series_equals_the_values_written():
    rng = np.random.default_rng(0)
    names = ["link1", "link2", "motor1", "motor2"]
    rows = rng.normal(size=(50, 12))
    raws = [joint_state(k * 1_000_000, names, r[:4], r[4:8], r[8:]) for k, r in enumerate(rows)]
    stamps, got_names, (pos, vel, eff) = cdr_arrays.series(raws, cdr_arrays.joint_state_layout)
    assert got_names == names and np.array_equal(stamps, np.arange(50) * 1_000_000)
    assert np.array_equal(pos, rows[:, :4]) and np.array_equal(vel, rows[:, 4:8]) and np.array_equal(eff, rows[:, 8:])


def test_messages_with_another_layout_are_parsed_one_by_one():
    names = ["a", "b"]
    raws = [joint_state(1, names, [1, 2], [3, 4], [5, 6]),
            joint_state(2, names, [7, 8], [9, 10], [], frame="x"),       # same names, other length
            joint_state(3, names, [11, 12], [13, 14], [15, 16], frame="y")]  # same length as 1, other bytes
    stamps, _, (pos, vel, eff) = cdr_arrays.series(raws, cdr_arrays.joint_state_layout)
    assert np.array_equal(stamps, [1, 2, 3])
    assert np.array_equal(pos, [[1, 2], [7, 8], [11, 12]])
    assert np.isnan(eff[1]).all() and np.array_equal(eff[2], [15, 16])


def test_one_point_trajectory_series():
    point = JointTrajectoryPoint(positions=np.array([1.0, 2.0]), velocities=np.array([3.0, 4.0]),
                                 accelerations=np.array([5.0, 6.0]), effort=np.array([]),
                                 time_from_start=Duration(sec=0, nanosec=0))
    msg = JointTrajectory(header=Header(stamp=Time(sec=2, nanosec=5), frame_id=""), joint_names=["a", "b"],
                          points=[point])
    raw = bytes(store.serialize_cdr(msg, "trajectory_msgs/msg/JointTrajectory"))
    stamps, names, (p, v, a, e) = cdr_arrays.series([raw, raw], cdr_arrays.trajectory_layout)
    assert names == ["a", "b"] and stamps[0] == 2_000_000_005
    assert np.array_equal(a, [[5, 6], [5, 6]]) and e.shape == (2, 2) and np.isnan(e).all()   # no effort sent


def test_a_message_with_other_names_adds_columns_by_name():
    raws = [joint_state(1, ["a", "b"], [1, 2], [], []),
            joint_state(2, ["b", "a", "w"], [20, 10, 99], [], []),    # reordered, and one name more
            joint_state(3, ["a", "b"], [3, 4], [], [])]
    stamps, names, (pos, vel, _) = cdr_arrays.series(raws, cdr_arrays.joint_state_layout)
    assert names == ["a", "b", "w"] and np.array_equal(stamps, [1, 2, 3])
    assert np.array_equal(pos, [[1, 2, np.nan], [10, 20, 99], [3, 4, np.nan]], equal_nan=True)
    assert np.isnan(vel).all()


def test_more_values_than_names_is_an_error():
    with pytest.raises(ValueError, match="3 values for 2 names"):
        cdr_arrays.series([joint_state(1, ["a", "b"], [1, 2, 3], [], [])], cdr_arrays.joint_state_layout)


def test_the_first_copy_of_each_stamp_in_stamp_order():
    assert cdr_arrays.first_of_each_stamp(np.array([30, 10, 30, 20, 10])).tolist() == [1, 3, 0]
    assert cdr_arrays.first_of_each_stamp(np.array([], dtype=np.int64)).tolist() == []


def test_clock_stamps_and_the_smallest_stamped_message():
    from arm_common.cdr import encode_clock
    raws = [encode_clock(t) for t in (5, 3_000_000_001)]
    stamps = cdr_arrays.clock_stamps(raws)
    assert stamps.dtype == np.int64 and stamps.tolist() == [5, 3_000_000_001]
    assert cdr_arrays.STAMPED_MIN_BYTES == len(raws[0]) == 12    # the encapsulation and a Time: 4 + 4 + 4 bytes


def test_malformed_messages_are_named_and_left_out_when_asked():
    good = joint_state(1, ["a"], [1], [], [])
    cut = good[:-3]
    reported = []
    stamps, names, (pos, _, _) = cdr_arrays.series([cut, good, cut, joint_state(2, ["a"], [2], [], [])],
                                                   cdr_arrays.joint_state_layout,
                                                   lambda i, reason: reported.append((i, reason)))
    assert [i for i, _ in reported] == [0, 2] and all(r.startswith(f"message {i}: ") for i, r in reported)
    assert stamps.tolist() == [1, 2] and names == ["a"] and pos.tolist() == [[1.0], [2.0]]
    with pytest.raises(ValueError, match="^message 0: "):
        cdr_arrays.series([cut, good], cdr_arrays.joint_state_layout)
    with pytest.raises(ValueError, match="^message 1: "):
        cdr_arrays.series([good, cut], cdr_arrays.joint_state_layout)
    stamps, names, arrays = cdr_arrays.series([cut, cut], cdr_arrays.joint_state_layout, lambda i, r: None)
    assert stamps.dtype == np.int64 and len(stamps) == 0 and names == [] and arrays == []
    assert cdr_arrays.series([], cdr_arrays.joint_state_layout)[1:] == ([], [])


def test_a_count_that_is_neither_zero_nor_the_names_is_an_error_naming_the_message():
    raws = [joint_state(1, ["a", "b"], [1, 2], [3, 4], []), joint_state(2, ["a", "b"], [1, 2], [3], [])]
    with pytest.raises(ValueError, match="^message 1: an array of 1 values for 2 names$"):
        cdr_arrays.series(raws, cdr_arrays.joint_state_layout)


def test_large_stamps_and_many_rows_of_one_layout_read_exactly():
    t0 = (2**31 - 1) * 10**9 + 999_999_999          # the largest stamp an int32 sec and a uint32 nanosec hold
    raws = [joint_state(t0 - k, ["a"], [k], [-k], [0.5 * k]) for k in range(5)]
    stamps, _, (pos, vel, eff) = cdr_arrays.series(raws, cdr_arrays.joint_state_layout)
    assert stamps.tolist() == [t0 - k for k in range(5)]
    assert pos[:, 0].tolist() == [0, 1, 2, 3, 4] and vel[:, 0].tolist() == [0, -1, -2, -3, -4]
    assert eff[:, 0].tolist() == [0, 0.5, 1, 1.5, 2]
