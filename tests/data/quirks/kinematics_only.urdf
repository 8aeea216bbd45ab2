<?xml version="1.0"?>
<!-- dynval test quirk: a kinematics-only description (no <inertial> on any link), as most industrial
     support packages ship. Dynamics cannot be computed from it: dynval refuses it and says what is
     missing. -->
<robot name="kinematics-only">
  <link name="base_link"/>
  <link name="link_1"/>
  <link name="link_2"/>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="2"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="100" velocity="2"/>
  </joint>
</robot>
