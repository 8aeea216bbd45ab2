<?xml version="1.0"?>
<!-- dynval test quirk: a tool that is a point mass (1 kg, zero inertia), welded 0.5 m along x and 0.3 m
     along z from link1's origin. The moving body is link1 (2 kg at (0.5, 0, 0), diag(0.01, 0.2, 0.2)
     kg*m^2) + tool: mass 3 kg, centre of mass (0.5, 0, 0.1) m; parallel axes: link1 is 0.1 m below it
     (+ 2 * diag(0.01, 0.01, 0)), the tool 0.2 m above it (+ 1 * diag(0.04, 0.04, 0)): inertia about the
     centre of mass diag(0.07, 0.26, 0.2) kg*m^2. A calibration frame of 1e-9 kg with zero inertia
     hangs on the tool. -->
<robot name="point-mass-tool">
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
    <origin xyz="0.5 0 0.3" rpy="0 0 0"/>
  </joint>
  <link name="tool">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="calibration_weld" type="fixed">
    <parent link="tool"/>
    <child link="calibration_frame"/>
  </joint>
  <link name="calibration_frame">
    <inertial>
      <mass value="1e-9"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
