<?xml version="1.0"?>
<!-- dynval test quirk: a second package, outside the arm's folder -->
<package format="3">
  <name>my_tools</name>
  <version>0.0.0</version>
  <description>A tool frame macro for dynval's tests.</description>
  <maintainer email="none@example.invalid">dynval</maintainer>
  <license>BSD-3-Clause</license>
</package>
