<?xml version="1.0"?>
<!-- dynval test quirk: a xacro arm that includes its macros by $(find), takes an argument and includes a
     second package's file (found by a package-dir option or ROS_PACKAGE_PATH). Expanded with the defaults:
     link1 a rod of 3 kg and 1.2 m, link2 one of 1.5 kg and 0.8 m (radius 0.05 m), both joints revolute
     about z; the tool from my_tools is a massless frame 0.8 m out. -->
<robot name="xacro-arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="upper_length" default="1.2"/>
  <xacro:property name="upper" value="$(arg upper_length)"/>
  <xacro:property name="lower" value="0.8"/>
  <xacro:include filename="$(find my_arm_description)/urdf/link.xacro"/>
  <xacro:include filename="$(find my_tools)/urdf/tool.xacro"/>
  <link name="base"/>
  <xacro:rod name="link1" mass="3.0" length="${upper}" radius="0.05"/>
  <xacro:rod name="link2" mass="1.5" length="${lower}" radius="0.05"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="${-pi}" upper="${pi}" effort="100" velocity="10"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="${upper} 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="${-pi}" upper="${pi}" effort="100" velocity="10"/>
  </joint>
  <xacro:tool parent="link2" offset="${lower}"/>
</robot>
