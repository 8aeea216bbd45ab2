<?xml version="1.0"?>
<!-- The 6R2T arm: the paper's 2R arm ("Advanced Dynamics Processes Applied to an Articulated Robot",
     section 4, Figure 15) driven by two linear actuators. Figure 15 is not in the paper's text: this
     geometry is the project's reconstruction, fixed in docs/paper-6r2t.md.
     Model "uniform": links 1 and 2 are uniform slender rods, JS = m*L^2/12 (54 and 31.25 kg*m^2).
     Plane x-y, every revolute axis along z; gravity (-y) is set by dynval, not here.
     Lengths m, masses kg, inertias kg*m^2 about the centre of mass (izz is the planar one; ixx/iyy
     only keep each inertia positive definite and are irrelevant to planar motion).

     URDF describes trees only. The spanning tree here:
       base -joint_A (revolute, A = (0, 0))-> link1 (AB = 6, m 18, centre 3 from A)
         link1 -joint_B (revolute at B, AB = 6)-> link2 (BC = 5, m 15, centre 2.5 from B)
           link2 -fixed-> C (the end effector, where RT acts), link2 -fixed-> F (BF = 1.5)
         link1 -fixed-> D (AD = 3)
         link1 -joint_E (revolute at E, AE = 4)-> cylinder4 (m 4, centre 0.5 from E on its axis, izz 0.4)
           cylinder4 -joint_L4 (prismatic along the cylinder's x-axis, q = L4 = |EF|)-> rod4
             (m 2, centre 0.6 behind its tip, izz 0.2; the rod's frame origin IS its tip) -fixed-> rod4_tip
       base -joint_G (revolute on the ground at G = (2, 0))-> cylinder3 (m 4, centre 0.5 from G, izz 0.4)
         cylinder3 -joint_L3 (prismatic, q = L3 = |GD|)-> rod3 (m 2, centre 0.6 behind its tip, izz 0.2) -fixed-> rod3_tip
     The two loop closures (rod3_tip pinned to D, rod4_tip pinned to F) are declared in the closure
     file beside this one (same stem, .closures.yaml).
     Coordinates: joint_A = phi1 and joint_G = theta3 are absolute (against the x-axis); joint_B = phi2 - phi1
     and joint_E = theta4 - phi1 are relative to link 1; joint_L3, joint_L4 are the actuator lengths (m). -->
<robot name="paper-6r2t">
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
      <inertia ixx="0.0225" ixy="0" ixz="0" iyy="54" iyz="0" izz="54"/>
    </inertial>
  </link>
  <joint name="joint_B" type="revolute">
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
      <inertia ixx="0.01875" ixy="0" ixz="0" iyy="31.25" iyz="0" izz="31.25"/>
    </inertial>
  </link>
  <joint name="joint_C" type="fixed">
    <parent link="link2"/>
    <child link="C"/>
    <origin xyz="5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="C"/>
  <joint name="joint_F" type="fixed">
    <parent link="link2"/>
    <child link="F"/>
    <origin xyz="1.5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="F"/>
  <joint name="joint_D" type="fixed">
    <parent link="link1"/>
    <child link="D"/>
    <origin xyz="3 0 0" rpy="0 0 0"/>
  </joint>
  <link name="D"/>
  <joint name="joint_E" type="revolute">
    <parent link="link1"/>
    <child link="cylinder4"/>
    <origin xyz="4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1e6" velocity="100"/>
  </joint>
  <link name="cylinder4">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="0.4"/>
    </inertial>
  </link>
  <joint name="joint_L4" type="prismatic">
    <parent link="cylinder4"/>
    <child link="rod4"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="1.2" upper="3.6" effort="1e6" velocity="100"/>
  </joint>
  <link name="rod4">
    <inertial>
      <origin xyz="-0.6 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>
  <joint name="joint_rod4_tip" type="fixed">
    <parent link="rod4"/>
    <child link="rod4_tip"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="rod4_tip"/>
  <joint name="joint_G" type="revolute">
    <parent link="base"/>
    <child link="cylinder3"/>
    <origin xyz="2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="3.141592653589793" effort="1e6" velocity="100"/>
  </joint>
  <link name="cylinder3">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="0.4"/>
    </inertial>
  </link>
  <joint name="joint_L3" type="prismatic">
    <parent link="cylinder3"/>
    <child link="rod3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="1.2" upper="3.2" effort="1e6" velocity="100"/>
  </joint>
  <link name="rod3">
    <inertial>
      <origin xyz="-0.6 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>
  <joint name="joint_rod3_tip" type="fixed">
    <parent link="rod3"/>
    <child link="rod3_tip"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="rod3_tip"/>
</robot>
