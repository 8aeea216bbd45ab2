<?xml version="1.0"?>
<!-- dynval test quirk: a macro for a uniform rod along x (mass m, length L): centre of mass L/2,
     inertia about it diag(m r^2 / 2, m L^2 / 12, m L^2 / 12) with r the rod's radius. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="rod" params="name mass length radius">
    <link name="${name}">
      <inertial>
        <origin xyz="${length / 2} 0 0" rpy="0 0 0"/>
        <mass value="${mass}"/>
        <inertia ixx="${mass * radius ** 2 / 2}" ixy="0" ixz="0" iyy="${mass * length ** 2 / 12}" iyz="0"
                 izz="${mass * length ** 2 / 12}"/>
      </inertial>
    </link>
  </xacro:macro>
</robot>
