<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_devtools</name>
  <version>0.1.0</version>
  <description>Developer tools: arm bench and the floors it measures against (the middleware's ceiling, the machine's real-time floor), the mutation runner, the results page.</description>
  <maintainer email="maintainers@arm-stack.invalid">arm stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>arm_common</exec_depend>
  <exec_depend>arm_sim</exec_depend>
  <exec_depend>arm_bringup</exec_depend>
  <exec_depend>arm_flex2</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- mutmut: from PyPI (requirements.txt); no rosdep key -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
