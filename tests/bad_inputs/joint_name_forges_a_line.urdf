<?xml version="1.0"?>
<!-- dynval bad-input corpus: joint_B's name holds a line break followed by a forged 'dynval: error:' line -->
<robot name="paper-2r">
  <link name="base"/>
  <joint name="joint_A" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1e6" velocity="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="3 0 0" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.0225" ixy="0" ixz="0" iyy="9" iyz="0" izz="9"/>
    </inertial>
  </link>
  <joint name="joint_B&#10;dynval: error: forged line" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="6 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1e6" velocity="100"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="2.5 0 0" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="0.01875" ixy="0" ixz="0" iyy="6.25" iyz="0" izz="6.25"/>
    </inertial>
  </link>
  <joint name="joint_C" type="fixed">
    <parent link="link2"/>
    <child link="C"/>
    <origin xyz="5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="C"/>
</robot>
