"""flex2 with `ros2 launch` (a full ROS 2 Jazzy install: launch + launch_ros).

    ros2 launch arm_bringup flex2.launch.py
    ros2 launch arm_bringup flex2.launch.py scenario:=flex2-rotating set:="controller=pid_ff m2=0.1 L2=0.10"
    ros2 launch arm_bringup flex2.launch.py bag:=bags/my_run

The nodes and their parameters come from `arm_bringup.params_export.node_specs`, exactly as `arm run`
computes them: a bad setting, or a bag folder that exists already, stops the launch before any node starts
(one `[ERROR] [launch]` line naming it; `ros2 launch` returns 1). Every node gets `--ros-args -r
__node:=<name>` and its parameters; the sim's carry the run's description (scenario, settings, window) into
the recording. The recorder writes the bag (default `bags/<scenario>`, relative to the working directory).
When the sim exits, the launch shuts down: every other node gets SIGINT and exits 0 (the recorder once the
bag is closed; each has STOP_TIMEOUT_S before SIGTERM); `ros2 launch` returns 0 when the run completed and 1
when the sim ended it otherwise (diverged, a node failed), saying so. launch logs any non-zero exit as an
`[ERROR]`: a Ctrl-C is the user's own stop, so the nodes exit 0 then (ARM_INTERRUPTED_EXIT_CODE).
flex2.launch.xml and flex2.launch.yaml take the same arguments and include this file.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


STOP_TIMEOUT_S = "30"
STOPPED_ENV = {"ARM_INTERRUPTED_EXIT_CODE": "0"}   # arm_common.errors: a node stopped by a signal exits 0


class RunFailed(RuntimeError):
    """The run cannot start, or it did not complete: launch logs the text and returns 1."""


def end_of_run(event, context):
    """When the sim exits: shut the launch down; a run that did not complete fails the launch."""
    if event.returncode != 0:
        raise RunFailed(f"the run did not complete: the sim exited {event.returncode} (3: diverged, 4: a node "
                        "failed or stopped answering; its log above says why)")
    return [EmitEvent(event=Shutdown(reason="the sim ended the run"))]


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
    specs = node_specs(scenario, overrides, bag=bag)
    refuse_existing_bag(specs[0].params["bag"])
    # After the SIGINT of the shutdown, a node may take seconds on a loaded machine (the recorder closes its
    # bag): launch's default of 5 s before SIGTERM cut it short, and reported it as an error.
    nodes = {spec.name: Node(package=spec.package, executable=spec.executable, name=spec.name,
                             parameters=[parameters(spec)], output="screen", sigterm_timeout=STOP_TIMEOUT_S,
                             additional_env=STOPPED_ENV)
             for spec in specs}
    end = RegisterEventHandler(OnProcessExit(target_action=nodes["sim"], on_exit=end_of_run))
    return list(nodes.values()) + [end]


def refuse_existing_bag(bag: str) -> None:
    """The recorder never overwrites: a bag folder that exists would fail the run after every node started."""
    import os
    if os.path.exists(bag):
        raise RunFailed(f"bag = {bag!r} exists already: choose another with bag:=DIR, or move it away")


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
