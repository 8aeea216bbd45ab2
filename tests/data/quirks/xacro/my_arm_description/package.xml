<?xml version="1.0"?>
<!-- dynval test quirk: the package a xacro file finds with $(find my_arm_description) -->
<package format="3">
  <name>my_arm_description</name>
  <version>0.0.0</version>
  <description>A two-link arm written for dynval's tests (xacro with includes).</description>
  <maintainer email="none@example.invalid">dynval</maintainer>
  <license>BSD-3-Clause</license>
</package>
