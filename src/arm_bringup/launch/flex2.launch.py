"""flex2 with `ros2 launch` (a full ROS 2 Jazzy install: launch + launch_ros).

    ros2 launch arm_bringup flex2.launch.py
    ros2 launch arm_bringup flex2.launch.py scenario:=flex2-rotating set:="controller=pid_ff m2=0.1 L2=0.10"
    ros2 launch arm_bringup flex2.launch.py bag:=bags/my_run

The nodes and their parameters come from `arm_bringup.stacks.resolve` (through
`arm_bringup.params_export.node_specs`), exactly as `arm run` computes them: a bad setting stops the launch
before any node starts. Every node gets `--ros-args -r __node:=<name>` and its parameters; the recorder
writes the bag (default `bags/<scenario>`, relative to the working directory; it must not exist yet).
The run ends when `sim` exits; then stop the launch (Ctrl-C) and the recorder closes the bag.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def node_actions(context, *args, **kwargs):
    from arm_common import scenarios
    from arm_bringup.params_export import node_specs

    scenario = LaunchConfiguration("scenario").perform(context)
    overrides = scenarios.parse_sets(LaunchConfiguration("set").perform(context).split())
    bag = LaunchConfiguration("bag").perform(context) or None
    return [Node(package=spec.package, executable=spec.executable, name=spec.name,
                 parameters=[dict(spec.params)], output="screen")
            for spec in node_specs(scenario, overrides, bag=bag)]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="flex2-point",
                              description="scenario name (see `arm list`) or scenario file"),
        DeclareLaunchArgument("set", default_value="",
                              description="setting overrides, space-separated key=value pairs"),
        DeclareLaunchArgument("bag", default_value="",
                              description="bag directory the recorder creates (default bags/<scenario>)"),
        OpaqueFunction(function=node_actions),
    ])
