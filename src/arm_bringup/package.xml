<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_bringup</name>
  <version>0.1.0</version>
  <description>The arm command, the process launcher, layouts and containers, sweeps, launch files.</description>
  <maintainer email="maintainers@arm-stack.invalid">arm stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>arm_common</exec_depend>
  <exec_depend>arm_flex2</exec_depend>
  <exec_depend>arm_rrr</exec_depend>
  <exec_depend>arm_rpp</exec_depend>
  <exec_depend>arm_sim</exec_depend>
  <exec_depend>arm_control</exec_depend>
  <exec_depend>arm_motor_drive</exec_depend>
  <exec_depend>arm_recording</exec_depend>
  <exec_depend>arm_analysis</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- python-control, mcap, mcap-ros2-support: from PyPI (requirements.txt); no rosdep keys -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
