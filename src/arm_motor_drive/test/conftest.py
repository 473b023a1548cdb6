"""What arm_motor_drive's tests share: the published parameter reference, and in-process rclpy for the driver
node's tests (tests/support/node_probe.py)."""
from node_probe import Probe, probe_for, ros_context  # noqa: F401  (fixtures)
from parameter_reference import published_rows  # noqa: F401  (a fixture)
