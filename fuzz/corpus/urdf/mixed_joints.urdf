<?xml version="1.0"?>
<!--
  Cross-check fixture: every movable joint kind of the ambidex contract (revolute, continuous,
  prismatic), an unaligned and a negative axis, fixed joints with rotated origins, full inertia
  tensors with rotated inertial frames, a massless link, a link merged through a fixed joint, and
  joint names chosen so that the URDF file order (the ambidex q order):
      z_slide, m_spin, b_tilt, a_side, y_roll, c_lift
  differs from Pinocchio's depth-first order (children visited by joint name):
      z_slide, a_side, y_roll, c_lift, m_spin, b_tilt
  Links are declared out of tree order on purpose.
-->
<robot name="mixed_joints">
  <link name="tool">
    <inertial><origin xyz="0.01 0.0 0.02" rpy="0.3 0 0"/><mass value="0.2"/><inertia ixx="2e-4" ixy="1e-5" ixz="0" iyy="3e-4" iyz="-2e-5" izz="1.5e-4"/></inertial>
  </link>
  <link name="base"/>
  <joint name="z_slide" type="prismatic">
    <parent link="base"/><child link="carriage"/>
    <origin xyz="0.1 0.0 0.05" rpy="0 0 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.3" effort="50" velocity="1"/>
  </joint>
  <link name="carriage">
    <inertial><origin xyz="0 0 0.01" rpy="0 0 0"/><mass value="1.5"/><inertia ixx="4e-3" ixy="0" ixz="2e-4" iyy="5e-3" iyz="0" izz="6e-3"/></inertial>
  </link>
  <joint name="m_spin" type="continuous">
    <parent link="carriage"/><child link="rotor"/>
    <origin xyz="0 0.05 0.1" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="rotor">
    <inertial><origin xyz="0.02 0.01 0" rpy="0 0.4 0"/><mass value="0.7"/><inertia ixx="1e-3" ixy="-5e-5" ixz="1e-5" iyy="1.2e-3" iyz="3e-5" izz="9e-4"/></inertial>
  </link>
  <joint name="b_tilt" type="revolute">
    <parent link="rotor"/><child link="arm"/>
    <origin xyz="0.15 0 0.02" rpy="0 0.5 0"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-4.0" upper="4.0" effort="10" velocity="3"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="0.4"/><inertia ixx="2e-4" ixy="0" ixz="0" iyy="1.4e-3" iyz="0" izz="1.4e-3"/></inertial>
  </link>
  <joint name="k_fix" type="fixed">
    <parent link="arm"/><child link="tool"/>
    <origin xyz="0.2 0.01 -0.03" rpy="-0.4 0.2 1.1"/>
  </joint>
  <joint name="a_side" type="revolute">
    <parent link="carriage"/><child link="side"/>
    <origin xyz="-0.05 -0.05 0.08" rpy="0 0 -0.7"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.2" effort="10" velocity="3"/>
  </joint>
  <link name="side">
    <inertial><origin xyz="0 -0.03 0.02" rpy="0.2 0.1 0"/><mass value="0.3"/><inertia ixx="3e-4" ixy="1e-5" ixz="-1e-5" iyy="2e-4" iyz="0" izz="3.5e-4"/></inertial>
  </link>
  <joint name="y_roll" type="continuous">
    <parent link="side"/><child link="roller"/>
    <origin xyz="0 -0.08 0.03" rpy="0.6 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="roller">
    <inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="0.25"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="5e-5"/></inertial>
  </link>
  <joint name="c_lift" type="prismatic">
    <parent link="roller"/><child link="lifter"/>
    <origin xyz="0.01 0 0.04" rpy="0 0.3 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.1" effort="20" velocity="0.5"/>
  </joint>
  <link name="lifter"/>
  <joint name="n_tip_fix" type="fixed">
    <parent link="lifter"/><child link="lifter_tip"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <link name="lifter_tip">
    <inertial><origin xyz="0 0 0.01" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
</robot>
