"""/diagnostics as the nodes publish it (arm_common.diagnostics): a standard DiagnosticArray of one status,
stamped with the simulated time of its step, read back by another serialiser."""
import pytest

pytest.importorskip("diagnostic_msgs.msg")

from rclpy.serialization import serialize_message  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from arm_common.diagnostics import ERROR, OK, WARN, diagnostic_array  # noqa: E402


def test_the_levels_are_diagnostic_msgs_own():
    # diagnostic_msgs/DiagnosticStatus: OK=0, WARN=1, ERROR=2 (bytes in rclpy).
    assert (OK, WARN, ERROR) == (b"\x00", b"\x01", b"\x02")


def test_one_status_stamped_with_the_steps_time_and_its_values_as_text():
    arr = diagnostic_array("current_driver", "arm_motor_drive", WARN, "rejected", 12_345_678_901,
                           {"steps": 300, "rejected": 2, "wall_s": "1.500"})
    assert (arr.header.stamp.sec, arr.header.stamp.nanosec) == (12, 345_678_901)
    (status,) = arr.status
    assert (status.level, status.name, status.message, status.hardware_id) == \
        (WARN, "current_driver", "rejected", "arm_motor_drive")
    assert [(kv.key, kv.value) for kv in status.values] == [("steps", "300"), ("rejected", "2"), ("wall_s", "1.500")]


def test_another_serialiser_reads_it_as_the_standard_message():
    store = get_typestore(Stores.ROS2_JAZZY)
    raw = serialize_message(diagnostic_array("sim", "arm_sim", ERROR, "diverged", 3_000_000_000, {"exit_code": 3}))
    back = store.deserialize_cdr(raw, "diagnostic_msgs/msg/DiagnosticArray")
    assert (back.header.stamp.sec, back.header.stamp.nanosec) == (3, 0)
    (status,) = back.status
    assert (status.level, status.name, status.hardware_id, status.message) == (2, "sim", "arm_sim", "diverged")
    assert [(kv.key, kv.value) for kv in status.values] == [("exit_code", "3")]


def test_a_float_stamp_is_taken_as_whole_nanoseconds():
    arr = diagnostic_array("sim", "arm_sim", OK, "ok", 2.5e9, {})
    assert (arr.header.stamp.sec, arr.header.stamp.nanosec) == (2, 500_000_000) and list(arr.status[0].values) == []
