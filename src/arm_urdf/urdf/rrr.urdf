<?xml version="1.0"?>
<!-- rrr: the planar three-link arm of the rrr system (Table 2 of its source), with the textbook rigid-body
     inertia: bars of 1 m, thickness 0.1 m and masses 5, 2, 1 kg, each with its centre of mass at mid-length
     and I = m (l^2 + b^2) / 12 about it. The plane is the base's x-z plane: the joints turn about -y, so a
     positive angle lifts the bar from +x towards +z (the source's y, against gravity). Relative angles, 0 on
     the horizontal. One direct-drive motor of 1 N m/A per joint (the source has no drives: the current
     reads as the torque). Position limits of +-2 pi: the source's inverse kinematics leaves theta3 outside
     (-pi, pi] on parts of its path. -->
<robot name="rrr">
  <link name="base"/>
  <link name="bar1">
    <inertial><origin xyz="0.5 0 0"/><mass value="5.0"/>
      <inertia ixx="0.008333333333333335" ixy="0" ixz="0" iyy="0.42083333333333334" iyz="0" izz="0.42083333333333334"/>
    </inertial>
    <visual><origin xyz="0.5 0 0"/><geometry><box size="1.0 0.1 0.1"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material></visual>
  </link>
  <link name="bar2">
    <inertial><origin xyz="0.5 0 0"/><mass value="2.0"/>
      <inertia ixx="0.003333333333333334" ixy="0" ixz="0" iyy="0.16833333333333333" iyz="0" izz="0.16833333333333333"/>
    </inertial>
    <visual><origin xyz="0.5 0 0"/><geometry><box size="1.0 0.1 0.1"/></geometry>
      <material name="green"><color rgba="0.2 0.7 0.3 1"/></material></visual>
  </link>
  <link name="bar3">
    <inertial><origin xyz="0.5 0 0"/><mass value="1.0"/>
      <inertia ixx="0.001666666666666667" ixy="0" ixz="0" iyy="0.08416666666666667" iyz="0" izz="0.08416666666666667"/>
    </inertial>
    <visual><origin xyz="0.5 0 0"/><geometry><box size="1.0 0.1 0.1"/></geometry>
      <material name="red"><color rgba="0.8 0.2 0.2 1"/></material></visual>
  </link>
  <link name="tool"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="bar1"/><axis xyz="0 -1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="10" effort="1000"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="bar1"/><child link="bar2"/><origin xyz="1.0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="10" effort="1000"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="bar2"/><child link="bar3"/><origin xyz="1.0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="10" effort="1000"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="bar3"/><child link="tool"/><origin xyz="1.0 0 0"/>
  </joint>
  <transmission name="transmission1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor1"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="transmission2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor2"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="transmission3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint3"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor3"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
