<?xml version="1.0"?>
<!-- dynval test quirk: a massless tool frame welded at the end of a link -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="tool" params="parent offset">
    <link name="tool"/>
    <joint name="tool_weld" type="fixed">
      <parent link="${parent}"/>
      <child link="tool"/>
      <origin xyz="${offset} 0 0" rpy="0 0 0"/>
    </joint>
  </xacro:macro>
</robot>
