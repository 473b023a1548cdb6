<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_recording</name>
  <version>0.1.0</version>
  <description>The MCAP recorder node, the rosbag2-compatible bag writer and reader, and reindexing.</description>
  <maintainer email="maintainers@arm-stack.invalid">arm stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>arm_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
