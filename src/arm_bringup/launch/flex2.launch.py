"""flex2 with `ros2 launch` (a full ROS 2 Jazzy install: launch + launch_ros).

    ros2 launch arm_bringup flex2.launch.py
    ros2 launch arm_bringup flex2.launch.py scenario:=flex2-rotating set:="controller=pid_ff m2=0.1 L2=0.10"
    ros2 launch arm_bringup flex2.launch.py bag:=bags/my_run

The nodes and their parameters come from `arm_bringup.params_export.node_specs`, exactly as `arm run`
computes them: a bad setting stops the launch before any node starts. Every node gets `--ros-args -r
__node:=<name>` and its parameters; the sim's carry the run's description (scenario, settings, window) into
the recording. The recorder writes the bag (default `bags/<scenario>`, relative to the working directory; it
must not exist yet). When the sim exits, the launch shuts down: every other node gets SIGINT and exits 0
(the recorder once the bag is closed; each has STOP_TIMEOUT_S before SIGTERM), and `ros2 launch` returns
0. flex2.launch.xml and flex2.launch.yaml take the same arguments and include this file.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


STOP_TIMEOUT_S = "30"


def parameters(spec) -> dict:
    """The node's parameters, each string kept a string (launch_ros would read '{...}' or 'true' as YAML)."""
    return {name: ParameterValue(value, value_type=str) if isinstance(value, str) else value
            for name, value in spec.params.items()}


def node_actions(context, *args, **kwargs):
    from arm_common import scenarios
    from arm_bringup.params_export import node_specs

    scenario = LaunchConfiguration("scenario").perform(context)
    overrides = scenarios.parse_sets(LaunchConfiguration("set").perform(context).split())
    bag = LaunchConfiguration("bag").perform(context) or None
    # After the SIGINT of the shutdown, a node may take seconds on a loaded machine (the recorder closes its
    # bag): launch's default of 5 s before SIGTERM cut it short, and reported it as an error.
    nodes = {spec.name: Node(package=spec.package, executable=spec.executable, name=spec.name,
                             parameters=[parameters(spec)], output="screen", sigterm_timeout=STOP_TIMEOUT_S)
             for spec in node_specs(scenario, overrides, bag=bag)}
    end = RegisterEventHandler(OnProcessExit(target_action=nodes["sim"], on_exit=[
        EmitEvent(event=Shutdown(reason="the sim ended the run"))]))
    return list(nodes.values()) + [end]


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
