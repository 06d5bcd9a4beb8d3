<?xml version="1.0"?>
<!-- A valid planar 2R arm: the base for the malformed-input tests (each bad URDF is this file
     with one edit) and for scenario files that load a URDF relative to themselves. -->
<robot name="two_link">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="5"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="5"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <joint name="tip_fixed" type="fixed">
    <parent link="l2"/><child link="tip"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
