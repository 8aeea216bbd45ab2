<?xml version="1.0"?>
<!-- dynval test quirk: the base is welded to a link "world" that the file names but never declares
     (a simulator convention). One pendulum: link1 (m = 2 kg, centre of mass 0.5 m along x, Izz = 0.2
     kg*m^2 about it) on a revolute joint about z; the tests put gravity along -y. -->
<robot name="world-pendulum">
  <joint name="weld" type="fixed">
    <parent link="world"/>
    <child link="base"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
  </joint>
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
</robot>
