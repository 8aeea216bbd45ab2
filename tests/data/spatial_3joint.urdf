<?xml version="1.0"?>
<!-- A spatial 3-joint arm written for the lagrange tests (dynval): no symmetry to hide behind.
     joint 1 continuous, joint 2 revolute, joint 3 prismatic; every axis tilted (joint 2's is not
     normalized on purpose), every origin with an rpy, every centre of mass off the link origin and
     every inertia full (products of inertia) and rotated by its own rpy. A fixed tool with mass. -->
<robot name="spatial-3joint">
  <link name="base">
    <inertial>
      <origin xyz="0.01 0.02 0.03" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="j1" type="continuous">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0.05 -0.02 0.30" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0.2672612419124244 0.5345224838248488 0.8017837257372732"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.03 0.10 0.15" rpy="0.4 0.1 -0.7"/>
      <mass value="2.3"/>
      <inertia ixx="0.031" ixy="0.002" ixz="-0.004" iyy="0.027" iyz="0.003" izz="0.012"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.02 0.25 0.18" rpy="-0.6 0.35 1.1"/>
    <axis xyz="1 -2 0.5"/>
    <limit lower="-2.5" upper="2.5" effort="200" velocity="5"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0.22 -0.04 0.06" rpy="-0.3 0.8 0.2"/>
      <mass value="1.7"/>
      <inertia ixx="0.011" ixy="-0.0015" ixz="0.0021" iyy="0.043" iyz="-0.0012" izz="0.039"/>
    </inertial>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.40 0.03 -0.05" rpy="0.25 -0.45 0.15"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-0.1" upper="0.3" effort="500" velocity="1"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.05 0.02 0.12" rpy="1.2 -0.5 0.9"/>
      <mass value="0.9"/>
      <inertia ixx="0.006" ixy="0.0007" ixz="-0.0004" iyy="0.0045" iyz="0.0009" izz="0.0052"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="l3"/>
    <child link="tool"/>
    <origin xyz="0.07 -0.03 0.20" rpy="0.3 0.2 -0.4"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0.01 0.015 0.02" rpy="-0.2 0.6 0.1"/>
      <mass value="0.4"/>
      <inertia ixx="0.0009" ixy="0.0001" ixz="0.0002" iyy="0.0011" iyz="-0.00015" izz="0.0007"/>
    </inertial>
  </link>
</robot>
