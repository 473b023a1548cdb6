<!-- flex2 with `ros2 launch arm_bringup flex2.launch.xml [scenario:=...] [set:="k=v ..."] [bag:=...]`
     (a full ROS 2 Jazzy install). The same arguments as flex2.launch.py, which it includes: the nodes are
     resolved as `arm run` resolves them, and the launch ends (returning 0) when the sim ends the run.
     compose.yaml uses the committed parameter files of params/flex2-point instead. -->
<launch>
  <arg name="scenario" default="flex2-point" description="scenario name (see `arm list`) or scenario file"/>
  <arg name="set" default="" description="setting overrides, space-separated key=value pairs"/>
  <arg name="bag" default="" description="bag directory the recorder creates (default bags/&lt;scenario&gt;)"/>
  <include file="$(find-pkg-share arm_bringup)/launch/flex2.launch.py">
    <arg name="scenario" value="$(var scenario)"/>
    <arg name="set" value="$(var set)"/>
    <arg name="bag" value="$(var bag)"/>
  </include>
</launch>
