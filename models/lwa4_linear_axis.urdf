<?xml version="1.0"?>
<!-- The built-in LWA4 (models/lwa4.urdf, unchanged below the carriage) mounted on a
     prismatic linear axis along world x: 8 joints, for task-stack tests and experiments on
     a chain with more than 7 joints (docs/design.md §12). The carriage is a 10 kg box
     (0.3 x 0.2 x 0.1 m); the arm's base sits on its top face, 0.05 m above the rail frame.
     Written by hand for lwa4 (MIT OR Apache-2.0). Units: m, kg, rad. -->
<robot name="lwa4_linear_axis">
  <link name="rail"/>
  <joint name="rail_joint" type="prismatic">
    <parent link="rail"/>
    <child link="carriage"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="1.0" effort="500.0" velocity="1.0"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.041666666666666664" ixy="0.0" ixz="0.0" iyy="0.08333333333333333" iyz="0.0" izz="0.10833333333333334"/>
    </inertial>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="carriage"/>
    <child link="link_1"/>
    <origin xyz="0.0 0.0 0.35" rpy="1.5707963267948963 0.0 0.0"/>
    <axis xyz="0.0 1.0 6.123233995736766e-17"/>
    <limit lower="-3.1216" upper="3.1216" effort="216.0" velocity="0.436"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0.0 -0.15 -2.7755575615628914e-17" rpy="0 0 0"/>
      <mass value="3.6"/>
      <inertia ixx="0.030240000000000003" ixy="0.0" ixz="0.0" iyy="0.00648" iyz="-5.275779813018745e-18" izz="0.030240000000000003"/>
    </inertial>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948963 0.0 0.0"/>
    <axis xyz="0.0 -1.0 6.123233995736766e-17"/>
    <limit lower="-2.12" upper="2.12" effort="216.0" velocity="0.436"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.003920000000000001" ixy="0.0" ixz="0.0" iyy="0.003920000000000001" iyz="0.0" izz="0.003920000000000001"/>
    </inertial>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.0 0.0 0.328" rpy="1.5707963267948963 0.0 0.0"/>
    <axis xyz="0.0 1.0 6.123233995736766e-17"/>
    <limit lower="-3.1216" upper="3.1216" effort="81.5" velocity="0.419"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0.0 -0.16400000000000003 -5.551115123125783e-17" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01973066666666667" ixy="0.0" ixz="0.0" iyy="0.003599999999999999" iyz="-3.581727507177373e-18" izz="0.01973066666666667"/>
    </inertial>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948963 0.0 0.0"/>
    <axis xyz="0.0 -1.0 6.123233995736766e-17"/>
    <limit lower="-2.16" upper="2.16" effort="81.5" velocity="0.419"/>
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0023520000000000004" ixy="0.0" ixz="0.0" iyy="0.0023520000000000004" iyz="0.0" izz="0.0023520000000000004"/>
    </inertial>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.0 0.0 0.317248" rpy="1.5707963267948963 0.0 0.0"/>
    <axis xyz="0.0 1.0 6.123233995736766e-17"/>
    <limit lower="-3.1216" upper="3.1216" effort="20.7" velocity="0.436"/>
  </joint>
  <link name="link_5">
    <inertial>
      <origin xyz="0.0 -0.158624 0.0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.011144629350399997" ixy="0.0" ixz="0.0" iyy="0.0021599999999999987" iyz="-1.9949884745074083e-18" izz="0.011144629350399997"/>
    </inertial>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948963 0.0 0.0"/>
    <axis xyz="0.0 -1.0 6.123233995736766e-17"/>
    <limit lower="-2.07" upper="2.07" effort="15.0" velocity="1.257"/>
  </joint>
  <link name="link_6">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="1.9"/>
      <inertia ixx="0.0037240000000000007" ixy="0.0" ixz="0.0" iyy="0.0037240000000000007" iyz="0.0" izz="0.0037240000000000007"/>
    </inertial>
  </link>
  <joint name="joint_7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.94" upper="2.94" effort="15.0" velocity="1.257"/>
  </joint>
  <link name="link_7">
    <inertial>
      <origin xyz="0.0 0.0 0.03785000000000005" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="6.887704166666667e-5" ixy="0.0" ixz="0.0" iyy="6.887704166666667e-5" iyz="0.0" izz="8.999999999999999e-5"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link_7"/>
    <child link="tool"/>
    <origin xyz="0.0 0.0 0.0757" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="tool"/>
</robot>
