<?xml version="1.0"?>
<!-- A planar two-link arm in the x-z plane (dynval's example for checking your own model). Both joints turn
     about -y, so a positive angle lifts the arm from the x axis towards +z (gravity is -z); link i is a rod of
     length l_i with its centre of mass at lc_i along its own x axis. l1 = 0.5 m, lc1 = 0.25 m, m1 = 2 kg,
     I1 = 0.05 kg*m^2 (about its centre of mass, around y); lc2 = 0.2 m, m2 = 1.5 kg, I2 = 0.03 kg*m^2. -->
<robot name="two-link">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1" upper="3.1" effort="100" velocity="10"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1" upper="3.1" effort="100" velocity="10"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
  </link>
</robot>
