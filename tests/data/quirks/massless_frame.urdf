<?xml version="1.0"?>
<!-- dynval test quirk: a tool frame with mass 0 and a non-zero inertia (diag 0.1, 0.2, 0.3 kg*m^2 in its
     own axes, turned 90 degrees about z by its fixed joint) welded to link1, as a physics engine's Panda
     file has panda_link8. The moving body is link1 + tool: mass 2 kg, centre of mass (0.5, 0, 0) m in
     link1's frame, inertia about it diag(0.01, 0.2, 0.2) + diag(0.2, 0.1, 0.3) = diag(0.21, 0.3, 0.5). -->
<robot name="massless-frame">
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
  <joint name="tool_weld" type="fixed">
    <parent link="link1"/>
    <child link="tool"/>
    <origin xyz="1.0 0 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/>
    </inertial>
  </link>
</robot>
