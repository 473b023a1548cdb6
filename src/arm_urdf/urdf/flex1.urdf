<?xml version="1.0"?>
<!-- flex1: the single-link arm with a flexible joint (Spong 1987), as arm_flex1.model has it.
     A 1 kg link whose centre of mass is 0.3 m from the joint (I = 0.01 + 1 * 0.3^2 = 0.1 kg m^2 about the
     joint), hanging straight down at q = 0, swinging about the base's y axis. The motor is a 60 W-class
     brushed DC motor of 26 mN m/A, rotor 3.4e-6 kg m^2 and friction 1e-6 N m s/rad, through a 100:1 gear
     (arm_flex1's k_t = 2.6 N m/A, J = 0.034 kg m^2 and b = 0.01 N m s/rad on the link side), and a series
     spring of 100 N m/rad. Gravity 9.81 m/s^2 along -z: the model's default. -->
<robot name="flex1" xmlns:arm="urn:arm-stack:urdf:1">
  <material name="steel"><color rgba="0.6 0.6 0.65 1"/></material>
  <link name="base">
    <visual><geometry><cylinder radius="0.04" length="0.06"/></geometry>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><material name="steel"/></visual>
  </link>
  <link name="bar">
    <inertial>
      <origin xyz="0 0 -0.3"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/>
    </inertial>
    <visual><geometry><cylinder radius="0.015" length="0.6"/></geometry>
      <origin xyz="0 0 -0.3"/><material name="orange"><color rgba="1 0.5 0.1 1"/></material></visual>
  </link>
  <!-- effort: 13 N m, the 5 A such a motor takes for a few seconds, through the gear -->
  <joint name="link" type="revolute">
    <parent link="base"/>
    <child link="bar"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="10" effort="13"/>
  </joint>
  <transmission name="link_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="link"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="motor">
      <mechanicalReduction>100</mechanicalReduction>
      <arm:motor torque_constant="0.026" rotor_inertia="3.4e-6" viscous_friction="1e-6"/>
      <arm:elastic stiffness="100"/>
    </actuator>
  </transmission>
</robot>
