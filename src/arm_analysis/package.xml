<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_analysis</name>
  <version>0.1.0</version>
  <description>The analysis of a recording without ROS: the stamp-paired loader, reports, plots and studies.</description>
  <maintainer email="maintainers@arm-stack.invalid">arm stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>arm_common</exec_depend>
  <exec_depend>arm_control</exec_depend>
  <exec_depend>arm_motor_drive</exec_depend>
  <exec_depend>arm_recording</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
