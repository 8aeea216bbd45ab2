<?xml version="1.0"?>
<!-- dynval test quirk: mimic_pair.urdf's arm (the elbow a <mimic> of the shoulder, q2 = -0.5 q1 + 0.2: one
     degree of freedom) with a Drake-style rotor behind each joint: shoulder 2e-4 kg*m^2 x 100^2 = 2.0 kg*m^2,
     elbow 5e-5 kg*m^2 x 80^2 = 0.32 kg*m^2 (reflected). The elbow's rotor turns -0.5 times as fast as the
     shoulder, so by virtual work the one coordinate's M gains 2.0 + (-0.5)^2 * 0.32 = 2.08 kg*m^2. -->
<robot name="mimic-rotor" xmlns:drake="http://drake.mit.edu">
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
  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="10"/>
    <mimic joint="shoulder" multiplier="-0.5" offset="0.2"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>
  <joint name="tip" type="fixed">
    <parent link="link2"/>
    <child link="C"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
  </joint>
  <link name="C"/>
  <transmission name="shoulder_tran">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder"/>
    <actuator name="shoulder_motor">
      <drake:gear_ratio value="100.0"/>
      <drake:rotor_inertia value="0.0002"/>
    </actuator>
  </transmission>
  <transmission name="elbow_tran">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow"/>
    <actuator name="elbow_motor">
      <drake:gear_ratio value="80.0"/>
      <drake:rotor_inertia value="0.00005"/>
    </actuator>
  </transmission>
</robot>
