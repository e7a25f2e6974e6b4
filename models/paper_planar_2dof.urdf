<?xml version="1.0"?>
<!--
  The planar chaser of Rybus et al., Tables I and II: a 60 kg satellite (1.875 kg m^2 about z,
  0.5 m x 0.5 m) carrying a 2-DoF arm whose first joint sits at (0.4, 0) m from the satellite
  centre of mass. Links are 0.6 m long, 4.5 / 1.5 kg, CoM at 0.3 m along the link,
  0.135 / 0.045 kg m^2 about their CoM. The root link's origin is the satellite CoM; load it with
  a planar root joint (pin.JointModelPlanar): every joint turns about z, which ffplan detects.
  Only the z inertias act in planar motion; the x/y entries are those of a thin plate/rod and
  exist only so the file describes a physical 3D body.
-->
<robot name="paper_planar_2dof">
  <link name="satellite">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="60.0"/>
      <inertia ixx="0.9375" ixy="0" ixz="0" iyy="0.9375" iyz="0" izz="1.875"/>
    </inertial>
    <visual>
      <geometry><box size="0.5 0.5 0.1"/></geometry>
      <material name="gold"><color rgba="0.85 0.7 0.25 1"/></material>
    </visual>
    <collision>
      <geometry><box size="0.5 0.5 0.1"/></geometry>
    </collision>
  </link>

  <joint name="joint_1" type="revolute">
    <parent link="satellite"/>
    <child link="link_1"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6179938779914944" upper="2.6179938779914944" effort="100" velocity="10"/>
  </joint>

  <link name="link_1">
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="4.5"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.135" iyz="0" izz="0.135"/>
    </inertial>
    <visual>
      <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.6"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.6"/></geometry>
    </collision>
  </link>

  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.6179938779914944" effort="100" velocity="10"/>
  </joint>

  <link name="link_2">
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.045" iyz="0" izz="0.045"/>
    </inertial>
    <visual>
      <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.6"/></geometry>
      <material name="steel"><color rgba="0.4 0.45 0.55 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.6"/></geometry>
    </collision>
  </link>

  <joint name="end_effector_joint" type="fixed">
    <parent link="link_2"/>
    <child link="end_effector"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
  </joint>
  <link name="end_effector"/>
</robot>
