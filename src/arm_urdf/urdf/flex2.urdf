<?xml version="1.0"?>
<!-- flex2: the 2-DOF arm with flexible joints driven by DC motors (Pereira 2022, section 2.5), its physically
     consistent ("physical") variant, with Table 2's values. Massless links of 0.8 m with a point mass of
     1 kg at each end; angles from the upward vertical, link 2's relative to link 1; the joints turn about
     the base's y axis. Link viscous friction k_a = 6 N m s/rad (<dynamics damping>); each joint a spring of
     k_s = 450 N m/rad with b_s = 510 N m s/rad between rotor and link; direct-drive motors (reduction 1) of
     k_t = 0.8 N m/A, J = 2e-4 kg m^2, b_v = 0.02 N m s/rad. Table 2's gravity is 9.8 m/s^2: build the model
     with gravity=(0, 0, -9.8). Link 2 is continuous: the rotating cases spin it without end. -->
<robot name="flex2" xmlns:arm="urn:arm-stack:urdf:1">
  <link name="base"/>
  <link name="arm1">
    <inertial><origin xyz="0 0 0.8"/><mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 0.4"/><geometry><cylinder radius="0.02" length="0.8"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.55 1"/></material></visual>
    <visual><origin xyz="0 0 0.8"/><geometry><sphere radius="0.05"/></geometry>
      <material name="mass"><color rgba="0.9 0.3 0.1 1"/></material></visual>
  </link>
  <link name="arm2">
    <inertial><origin xyz="0 0 0.8"/><mass value="1.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 0.4"/><geometry><cylinder radius="0.02" length="0.8"/></geometry>
      <material name="grey"/></visual>
    <visual><origin xyz="0 0 0.8"/><geometry><sphere radius="0.05"/></geometry>
      <material name="mass"/></visual>
  </link>
  <joint name="link1" type="revolute">
    <parent link="base"/><child link="arm1"/><axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793"/>
    <dynamics damping="6.0"/>
  </joint>
  <joint name="link2" type="continuous">
    <parent link="arm1"/><child link="arm2"/><origin xyz="0 0 0.8"/><axis xyz="0 1 0"/>
    <dynamics damping="6.0"/>
  </joint>
  <ros2_control name="flex2" type="system">
    <transmission name="transmission1">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor1" role="actuator1">
        <arm:motor torque_constant="0.8" rotor_inertia="0.0002" viscous_friction="0.02"/>
        <arm:elastic stiffness="450" damping="510"/>
      </actuator>
      <joint name="link1" role="joint1"><mechanical_reduction>1</mechanical_reduction></joint>
    </transmission>
    <transmission name="transmission2">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor2" role="actuator1">
        <arm:motor torque_constant="0.8" rotor_inertia="0.0002" viscous_friction="0.02"/>
        <arm:elastic stiffness="450" damping="510"/>
      </actuator>
      <joint name="link2" role="joint1"><mechanical_reduction>1</mechanical_reduction></joint>
    </transmission>
  </ros2_control>
</robot>
