"""The recorder's parameter schema and the topics of a run, with their message types (no ROS here)."""
from arm_common.parameters import Param

RUN_TOPICS = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/arm/reference": "trajectory_msgs/msg/JointTrajectory",
    "/arm/current/feedback": "sensor_msgs/msg/JointState",
    "/arm/current/feedforward": "sensor_msgs/msg/JointState",
    "/arm/motor_current": "sensor_msgs/msg/JointState",
    "/arm/motor_command": "sensor_msgs/msg/JointState",
    "/arm/drive": "sensor_msgs/msg/JointState",
    "/arm/loop_timing": "sensor_msgs/msg/JointState",
    "/arm/controller_design": "std_msgs/msg/String",
    "/arm/run_description": "std_msgs/msg/String",
    "/arm/markers": "visualization_msgs/msg/MarkerArray",
    "/arm/tracking_error": "sensor_msgs/msg/JointState",
    "/arm/applied_current": "sensor_msgs/msg/JointState",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}

RECORDER_PARAMETERS = (
    Param("bag", "str", "", "bag directory to create (its name is the run's name)"),
    Param("topics", "str", ",".join(RUN_TOPICS), "comma-separated topics to record"),
    Param("run_info", "str", "", "JSON file with the run's scenario and resolved parameters"),
    # 16 KiB: closing a chunk (zstd, and its message index built in Python) at 64 KiB took long enough to make
    # a 1 kHz loop sharing the recorder's process miss a tick about every 65 steps; bags are 26 % larger.
    Param("chunk_size", "int", 16 * 1024, "MCAP chunk size: a killed run loses at most one chunk", "bytes",
          min=1024, max=64 * 1024 * 1024),
)
