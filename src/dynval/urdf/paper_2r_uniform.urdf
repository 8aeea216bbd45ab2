<?xml version="1.0"?>
<!-- The 2R planar arm of "Advanced Dynamics Processes Applied to an Articulated Robot", Appendix A.
     Model "uniform": uniform slender rods, JS = m*L^2/12 (54 and 31.25 kg*m^2).
     Plane x-y, joint axes along z; gravity (-y) is set by dynval, not here.
     AB = 6 m, BC = 5 m, 3 kg/m (m1 = 18 kg, m2 = 15 kg), centres of mass at mid-link.
     ixx = m*r^2/2 with r = 0.05 m (a rod's own axis; irrelevant to planar motion, keeps the inertia positive definite).
     Joint angles are Pinocchio's relative angles: q1 = phi1, q2 = phi2 - phi1. -->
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
</robot>
