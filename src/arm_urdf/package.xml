<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_urdf</name>
  <version>0.1.0</version>
  <description>Any arm from a URDF file: the description with its motors and elastic transmissions, the model (Pinocchio), the simulator's plant, the controllers' design on arm_control's nodes, the report, and its System.</description>
  <maintainer email="maintainers@arm-stack.invalid">arm stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>arm_common</exec_depend>
  <exec_depend>arm_sim</exec_depend>
  <exec_depend>arm_control</exec_depend>
  <exec_depend>arm_motor_drive</exec_depend>
  <exec_depend>arm_recording</exec_depend>
  <exec_depend>arm_analysis</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- pin (Pinocchio) and, for the Panda, example-robot-data: from PyPI; no rosdep keys -->

  <test_depend>python3-pytest</test_depend>
  <!-- the tests compare with the hand-written models -->
  <test_depend>arm_flex1</test_depend>
  <test_depend>arm_flex2</test_depend>
  <test_depend>arm_rrr</test_depend>
  <test_depend>python3-yaml</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
