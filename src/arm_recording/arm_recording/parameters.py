"""The recorder's parameter schema and the topics of a run, with their message types (no ROS here)."""
from arm_common.parameters import Param, validate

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
    "/robot_description": "std_msgs/msg/String",
}

SPLIT_SETTINGS = ("max_bag_size", "max_bag_duration")   # also settings of `arm run`, given to its recorder

RECORDER_PARAMETERS = (
    Param("bag", "str", "", "bag directory to create (its name is the run's name); empty: bags/<time>, "
          "as `ros2 bag record` names rosbag2_<time>"),
    Param("topics", "str", ",".join(RUN_TOPICS), "comma-separated topics to record"),
    Param("run_info", "str", "", "JSON file with the run's scenario and resolved parameters"),
    # 16 KiB: closing a chunk (zstd, and its message index built in Python) at 64 KiB took long enough to make
    # a 1 kHz loop sharing the recorder's process miss a tick about every 65 steps; bags are 26 % larger.
    Param("chunk_size", "int", 16 * 1024, "MCAP chunk size: a killed run loses at most one chunk", "bytes",
          min=1024, max=64 * 1024 * 1024),
    Param("max_bag_size", "int", 0, "split the bag into numbered files of this size (the file past it gets the "
          "next message; ros2 bag record --max-bag-size); 0: one file", "bytes", min=0, max=2**50),
    Param("max_bag_duration", "float", 0, "split the bag into numbered files of this length of recording "
          "(ros2 bag record --max-bag-duration); 0: one file", "s", min=0.0, max=1e9),
)


def split_settings(settings: dict) -> dict:
    """The recorder's split parameters among a run's settings, checked (ParameterError names a bad one); only
    those the settings give."""
    schema = tuple(p for p in RECORDER_PARAMETERS if p.name in SPLIT_SETTINGS and p.name in settings)
    return validate(schema, {p.name: settings[p.name] for p in schema})
