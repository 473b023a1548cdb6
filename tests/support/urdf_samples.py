"""URDF texts for the tests: a spatial arm with every kind of joint and actuator, and helpers to build more."""
from pathlib import Path

URDF_DIR = Path(__file__).resolve().parents[2] / "src" / "arm_urdf" / "urdf"
NS = 'xmlns:arm="urn:arm-stack:urdf:1"'

# base -j1 (revolute z, rigid motor)- l1 -j2 (revolute y, elastic)- l2 -j3 (prismatic x, passive)- l3
#      -j4 (continuous, tilted axis, elastic)- l4 -tool (fixed)- tool
MIXED = f"""<?xml version="1.0"?>
<robot name="mixed" {NS}>
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.05 0.02 0.2" rpy="0.1 0 0.2"/><mass value="2.0"/>
    <inertia ixx="0.03" ixy="0.002" ixz="-0.001" iyy="0.025" iyz="0.003" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0 0.01"/><mass value="1.5"/>
    <inertia ixx="0.004" ixy="0" ixz="0.0005" iyy="0.02" iyz="0" izz="0.018"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.05 0.01 0"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0.02 0.03 0.04"/><mass value="0.3"/>
    <inertia ixx="0.0008" ixy="0.0001" ixz="0" iyy="0.0009" iyz="0" izz="0.0005"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0.05"/><mass value="0.2"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="3" effort="40"/><dynamics damping="0.2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" velocity="2" effort="30"/><dynamics damping="0.1"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.2" velocity="0.5" effort="100"/><dynamics damping="0.5"/></joint>
  <joint name="j4" type="continuous"><parent link="l3"/><child link="l4"/><origin xyz="0.1 0 0" rpy="0.3 -0.2 0.1"/>
    <axis xyz="0 0.6 0.8"/><limit velocity="4" effort="5"/><dynamics damping="0.05"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="l4"/><child link="tool"/><origin xyz="0 0 0.1"/></joint>
  <transmission name="t1"><type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="m1"><mechanicalReduction>50</mechanicalReduction>
      <arm:motor torque_constant="0.05" rotor_inertia="2e-5" viscous_friction="1e-5" current_limit="20"/></actuator>
  </transmission>
  <ros2_control name="mixed" type="system">
    <transmission name="t2"><plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="m2" role="actuator1">
        <arm:motor torque_constant="0.04" rotor_inertia="1e-5" viscous_friction="2e-6" current_limit="15"/>
        <arm:elastic stiffness="300" damping="2"/></actuator>
      <joint name="j2" role="joint1"><mechanical_reduction>80</mechanical_reduction></joint>
    </transmission>
    <transmission name="t4"><plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="m4" role="actuator1">
        <arm:motor torque_constant="0.02" rotor_inertia="3e-5" viscous_friction="1e-5" current_limit="5"/>
        <arm:elastic stiffness="50" damping="0.1"/></actuator>
      <joint name="j4" role="joint1"><mechanical_reduction>10</mechanical_reduction></joint>
    </transmission>
  </ros2_control>
</robot>
"""


def robot(body: str, name: str = "r") -> str:
    """A URDF text of `body` inside <robot> (our namespace declared)."""
    return f'<?xml version="1.0"?>\n<robot name="{name}" {NS}>\n{body}\n</robot>\n'


def links(*names: str, mass: float = 1.0) -> str:
    return "".join(f'<link name="{n}"><inertial><origin xyz="0 0 0.1"/><mass value="{mass}"/>'
                   f'<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
                   for n in names)


def joint(name: str, parent: str, child: str, kind: str = "revolute", extra: str = "") -> str:
    limit = '<limit lower="-1" upper="1" velocity="1" effort="1"/>' if kind in ("revolute", "prismatic") else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<axis xyz="0 1 0"/>{limit}{extra}</joint>')


def transmission(joint_name: str, actuator: str, inside: str = "", reduction: str = "10") -> str:
    """A ROS 1 transmission, `inside` placed in its actuator."""
    return (f'<transmission name="t_{joint_name}"><type>transmission_interface/SimpleTransmission</type>'
            f'<joint name="{joint_name}"/><actuator name="{actuator}">'
            f'<mechanicalReduction>{reduction}</mechanicalReduction>{inside}</actuator></transmission>')


def one_joint(inside: str = "", kind: str = "revolute", extra: str = "") -> str:
    """base -j- arm, one transmission with `inside` in its actuator."""
    return robot(links("base", "arm") + joint("j", "base", "arm", kind, extra) + transmission("j", "m", inside))
