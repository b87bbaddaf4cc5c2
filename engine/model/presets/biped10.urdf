<?xml version="1.0"?>
<!--
  biped10: the 10-DOF biped of the paper (Table 1), as a URDF for urdf::parseURDF.
  Every choice the paper leaves open is stated in ASSUMPTIONS.md beside this file.

  Frames: the root link l_foot sits at the world origin, the left ankle axis at (0, 0, 0) on the
  ground. Sagittal plane x-z: x forward, z up, y to the left. Every revolute axis is (0, -1, 0),
  so a positive angle turns +x towards +z (the planar convention of the job format).
  At all joint angles 0 the robot stands straight: left leg, pelvis and torso point up (+z), the
  right leg hangs from the pelvis down to the ground beside the left foot, both arms point
  forward (+x) from shoulders at z = 1.0 m.

  Table 1 link naming used here: L1 l_shank, L2 l_thigh, L3 r_thigh, L4 r_shank, L5 pelvis,
  L6 torso, L1a upper arms, L2a forearms. Feet and hands are massless. The paper counts 10 DOF but
  lists 3 per leg + 2 per arm + 1 spine = 11; this model has those 11 revolute joints.
  The end effector's 0.11 kg is not in this file: the preset adds it as the tip mass at r_hand.
-->
<robot name="biped10">

  <!-- ===== stance (left) leg: l_foot -> l_shank -> l_thigh -> pelvis ===== -->
  <link name="l_foot"/>

  <joint name="l_ankle" type="revolute">
    <parent link="l_foot"/>
    <child link="l_shank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="30" velocity="2.5"/>
  </joint>

  <link name="l_shank">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="0.32"/>
      <inertia ixx="0.0983" ixy="0" ixz="0" iyy="0.0983" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <joint name="l_knee" type="revolute">
    <parent link="l_shank"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="30" velocity="2.5"/>
  </joint>

  <link name="l_thigh">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="0.32"/>
      <inertia ixx="0.0983" ixy="0" ixz="0" iyy="0.0983" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <joint name="l_hip" type="revolute">
    <parent link="l_thigh"/>
    <child link="pelvis"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="30" velocity="2.5"/>
  </joint>

  <!-- ===== pelvis (L5) and torso (L6) ===== -->
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="0.32"/>
      <inertia ixx="0.0983" ixy="0" ixz="0" iyy="0.0983" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <joint name="spine" type="revolute">
    <parent link="pelvis"/>
    <child link="torso"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="30" velocity="2.5"/>
  </joint>

  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="0.32"/>
      <inertia ixx="0.0983" ixy="0" ixz="0" iyy="0.0983" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <!-- ===== swing (right) leg hanging from the pelvis: links point along local -z ===== -->
  <joint name="r_hip" type="revolute">
    <parent link="pelvis"/>
    <child link="r_thigh"/>
    <origin xyz="0 -0.1 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="30" velocity="2.5"/>
  </joint>

  <link name="r_thigh">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="0.32"/>
      <inertia ixx="0.0983" ixy="0" ixz="0" iyy="0.0983" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="30" velocity="2.5"/>
  </joint>

  <link name="r_shank">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="0.32"/>
      <inertia ixx="0.0983" ixy="0" ixz="0" iyy="0.0983" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <joint name="r_ankle" type="revolute">
    <parent link="r_shank"/>
    <child link="r_foot"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="30" velocity="2.5"/>
  </joint>

  <link name="r_foot"/>

  <!-- ===== right arm (the active one): links point along local +x ===== -->
  <joint name="r_shoulder" type="revolute">
    <parent link="torso"/>
    <child link="r_upper_arm"/>
    <origin xyz="0 -0.15 0.25" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1" upper="3.1" effort="17" velocity="2.5"/>
  </joint>

  <link name="r_upper_arm">
    <inertial>
      <origin xyz="0.1225 0 0" rpy="0 0 0"/>
      <mass value="0.135"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.054" iyz="0" izz="0.054"/>
    </inertial>
  </link>

  <joint name="r_elbow" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_forearm"/>
    <origin xyz="0.245 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="2.8" effort="17" velocity="2.5"/>
  </joint>

  <link name="r_forearm">
    <inertial>
      <origin xyz="0.1225 0 0" rpy="0 0 0"/>
      <mass value="0.135"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.054" iyz="0" izz="0.054"/>
    </inertial>
  </link>

  <!-- the tool point: the end effector and the payload sit here -->
  <joint name="r_tool" type="fixed">
    <parent link="r_forearm"/>
    <child link="r_hand"/>
    <origin xyz="0.245 0 0" rpy="0 0 0"/>
  </joint>

  <link name="r_hand"/>

  <!-- ===== left arm (held; the preset hangs it down, l_shoulder = -pi/2) ===== -->
  <joint name="l_shoulder" type="revolute">
    <parent link="torso"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0.15 0.25" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1" upper="3.1" effort="17" velocity="2.5"/>
  </joint>

  <link name="l_upper_arm">
    <inertial>
      <origin xyz="0.1225 0 0" rpy="0 0 0"/>
      <mass value="0.135"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.054" iyz="0" izz="0.054"/>
    </inertial>
  </link>

  <joint name="l_elbow" type="revolute">
    <parent link="l_upper_arm"/>
    <child link="l_forearm"/>
    <origin xyz="0.245 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="2.8" effort="17" velocity="2.5"/>
  </joint>

  <link name="l_forearm">
    <inertial>
      <origin xyz="0.1225 0 0" rpy="0 0 0"/>
      <mass value="0.135"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.054" iyz="0" izz="0.054"/>
    </inertial>
  </link>

  <joint name="l_tool" type="fixed">
    <parent link="l_forearm"/>
    <child link="l_hand"/>
    <origin xyz="0.245 0 0" rpy="0 0 0"/>
  </joint>

  <link name="l_hand"/>

</robot>
