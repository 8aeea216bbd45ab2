<?xml version="1.0"?>
<!-- A planar four-bar linkage in the vertical x-z plane (gravity -z), written for dynval's docs: a crank
     A-B (0.10 m, driven), a coupler B-C (0.35 m) and a rocker D-C (0.30 m) on a ground link A-D (0.30 m).
     URDF holds trees only: the tree is base -> crank -> coupler and base -> rocker; the loop is closed at
     C by four-bar.closures.yaml (the coupler's tip pinned to the rocker's tip). Every joint turns about
     -y, so a positive angle lifts a link from +x towards +z. SI units; each link a uniform rod along its
     x axis (iyy = izz = m L^2 / 12 about its centre of mass at mid-length). -->
<robot name="four-bar">
  <link name="base">
    <inertial><mass value="2.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="crank">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.5"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.000416667" iyz="0" izz="0.000416667"/></inertial>
  </link>
  <link name="coupler">
    <inertial><origin xyz="0.175 0 0"/><mass value="1.0"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.010208333" iyz="0" izz="0.010208333"/></inertial>
  </link>
  <link name="rocker">
    <inertial><origin xyz="0.15 0 0"/><mass value="0.8"/>
      <inertia ixx="0.00008" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <link name="coupler_tip"/>
  <link name="rocker_tip"/>
  <joint name="joint_crank" type="revolute">
    <parent link="base"/><child link="crank"/>
    <origin xyz="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-3.2" upper="3.2" effort="50" velocity="20"/>
  </joint>
  <joint name="joint_B" type="revolute">
    <parent link="crank"/><child link="coupler"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-3.2" upper="3.2" effort="50" velocity="20"/>
  </joint>
  <joint name="joint_rocker" type="revolute">
    <parent link="base"/><child link="rocker"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-3.2" upper="3.2" effort="50" velocity="20"/>
  </joint>
  <joint name="coupler_tip_joint" type="fixed">
    <parent link="coupler"/><child link="coupler_tip"/><origin xyz="0.35 0 0"/>
  </joint>
  <joint name="rocker_tip_joint" type="fixed">
    <parent link="rocker"/><child link="rocker_tip"/><origin xyz="0.3 0 0"/>
  </joint>
</robot>
