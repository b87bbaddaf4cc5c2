<?xml version="1.0"?>
<!--
  arm6: a generic 6-joint serial arm for property tests of the 3-D dynamics (M symmetric positive
  definite, inverse(forward(tau)) == tau, energy conservation, AD vs finite differences).
  UR-like layout with made-up but physically sensible numbers: j1 about the vertical z, j2..j4
  about parallel y axes (shoulder, elbow, wrist pitch), j5 about z (tilted 0.1 rad by its origin
  rpy, so the wrist axes are not exactly orthogonal), j6 about y. Link masses 0.5..4 kg, COMs off
  the joint axes, full inertia tensors (some with small products of inertia, one inertial frame
  rotated; every tensor is positive definite and satisfies the triangle inequality), joint
  origins with both translations and rpy rotations (including angles that are not multiples of
  pi/2).
  base_link is fixed to the world and carries no inertia (it never moves). tool0 is massless.
  Reach: shoulder (j2 axis) to elbow 0.40 m, elbow to wrist (j4) 0.36 m.
-->
<robot name="arm6">

  <link name="base_link"/>

  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.16" rpy="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="150" velocity="3.0"/>
  </joint>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0.004 0.018 -0.012" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.0102" ixy="0.0002" ixz="-0.0001" iyy="0.0098" iyz="0.0003" izz="0.0071"/>
    </inertial>
  </link>

  <joint name="j2" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.13 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="150" velocity="3.0"/>
  </joint>

  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0.012 -0.008 0.19" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0615" ixy="0.0001" ixz="-0.0012" iyy="0.0598" iyz="0.0004" izz="0.0076"/>
    </inertial>
  </link>

  <joint name="j3" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.11 0.40" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="80" velocity="3.0"/>
  </joint>

  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.006 0.004 0.165" rpy="0.05 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.0268" ixy="0" ixz="0.0005" iyy="0.0262" iyz="-0.0002" izz="0.0029"/>
    </inertial>
  </link>

  <joint name="j4" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist1_link"/>
    <origin xyz="0 0 0.36" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="28" velocity="3.0"/>
  </joint>

  <link name="wrist1_link">
    <inertial>
      <origin xyz="0.003 0.052 0.006" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0011" ixy="0.00003" ixz="0" iyy="0.0009" iyz="0" izz="0.0010"/>
    </inertial>
  </link>

  <joint name="j5" type="revolute">
    <parent link="wrist1_link"/>
    <child link="wrist2_link"/>
    <origin xyz="0 0.09 0" rpy="0.1 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="28" velocity="3.0"/>
  </joint>

  <link name="wrist2_link">
    <inertial>
      <origin xyz="-0.004 0.002 0.041" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0009" ixy="0" ixz="-0.00002" iyy="0.0010" iyz="0.00001" izz="0.0007"/>
    </inertial>
  </link>

  <joint name="j6" type="revolute">
    <parent link="wrist2_link"/>
    <child link="wrist3_link"/>
    <origin xyz="0 0 0.085" rpy="0 0 0.35"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="28" velocity="3.0"/>
  </joint>

  <link name="wrist3_link">
    <inertial>
      <origin xyz="0.002 0.031 -0.003" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.00041" iyz="0" izz="0.00030"/>
    </inertial>
  </link>

  <joint name="tool0_joint" type="fixed">
    <parent link="wrist3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0.075 0" rpy="-1.5707963267948966 0 0"/>
  </joint>

  <link name="tool0"/>

</robot>
