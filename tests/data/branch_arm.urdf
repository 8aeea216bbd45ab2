<?xml version="1.0"?>
<!-- A small fixed-base arm written for dynval's tests: a branch (so Pinocchio's depth-first joint order
     differs from the order of this file), a continuous joint (nq = 2 in Pinocchio), off-diagonal inertias,
     centres of mass off the joint axes, and a massless tool frame. SI units. -->
<robot name="branch_arm">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="5.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="link1">
    <inertial><origin xyz="0.01 0.02 0.15" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.020" ixy="0.001" ixz="-0.002" iyy="0.018" iyz="0.0015" izz="0.010"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.20 0.0 0.01" rpy="0.1 0.2 0.3"/><mass value="1.5"/>
      <inertia ixx="0.004" ixy="0.0005" ixz="0.0" iyy="0.025" iyz="-0.0004" izz="0.024"/></inertial>
  </link>
  <link name="link3">
    <inertial><origin xyz="0.05 0.01 0.0"/><mass value="0.5"/>
      <inertia ixx="0.0010" ixy="0" ixz="0.0001" iyy="0.0020" iyz="0" izz="0.0021"/></inertial>
  </link>
  <link name="side_link">
    <inertial><origin xyz="0.0 0.1 0.0"/><mass value="0.8"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.003"/></inertial>
  </link>
  <link name="tool"/>

  <joint name="j_roll" type="continuous">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit effort="10" velocity="6.0"/>
  </joint>
  <joint name="j_side" type="revolute">
    <parent link="link1"/><child link="side_link"/>
    <origin xyz="0 0.05 0.25" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="3.0"/>
  </joint>
  <joint name="j_pitch" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="3.0"/>
  </joint>
  <joint name="j_yaw" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="80" velocity="3.0"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link3"/><child link="tool"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
