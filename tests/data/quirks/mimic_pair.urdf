<?xml version="1.0"?>
<!-- dynval test quirk: a planar 2R arm whose elbow is a <mimic> of its shoulder, q2 = -0.5 q1 + 0.2:
     one degree of freedom. Link 1: m1 = 2 kg, centre of mass 0.5 m out, Izz = 0.2 kg*m^2 about it,
     length 1 m; link 2: m2 = 1 kg, centre of mass 0.4 m out, Izz = 0.05 kg*m^2. Both axes along z. -->
<robot name="mimic-pair">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="10"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="10"/>
    <mimic joint="shoulder" multiplier="-0.5" offset="0.2"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <joint name="tip" type="fixed">
    <parent link="link2"/>
    <child link="C"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
  </joint>
  <link name="C"/>
</robot>
