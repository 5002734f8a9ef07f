<?xml version="1.0"?>
<!--
  three_joint_arm: the reference robot of Zhang et al., "High-Order Sliding Mode Control for
  Three-Joint Rigid Manipulators Based on an Improved Particle Swarm Optimization Neural Network",
  Mathematics 10(19) 3418, 2022 (Section 2 and Section 7).

  Kinematics: joint 1 (base yaw) about the vertical z axis; joints 2 and 3 about horizontal axes.
  q2 is measured from the horizontal, positive upwards; q3 is relative to link 2.

  Inertial model (exactly the paper's closed-form M, C, G with its typos fixed, see
  docs/paper-mapping.md):
    * m2 = 10.764 kg as a point mass at r2 = 0.145 m along link 2 (l2 = 0.29 m);
    * m3 = 10.386 kg as a point mass at r3 = 0.0605 m along link 3 (l3 = 0.121 m);
    * m1 = 5.022 kg as a point mass on the joint-1 axis (it does not enter the dynamics);
    * the paper's "pseudo-inertias" I1 = 5.04, I2 = 10.99, I3 = 10.54 kg*m^2 are rotor inertias
      (Pinocchio armature), given in the <transmission> blocks with Drake's
      <drake:rotor_inertia>/<drake:gear_ratio> convention (reflected inertia = rotor_inertia * gear_ratio^2).
  l1 = 0.3 m is not given by the paper; it only places joint 2 above the base for drawing.
  Gravity is 9.8 m/s^2 in the paper: hoctl loads this robot with that value by default.

  Limits are hoctl's choice (the paper gives none): effort 150 N*m, velocity 3 rad/s.
  Visual geometry is primitive only (no mesh files).
-->
<robot name="three_joint_arm" xmlns:drake="http://drake.mit.edu">

  <material name="base_grey"><color rgba="0.35 0.35 0.38 1.0"/></material>
  <material name="link_orange"><color rgba="0.93 0.51 0.13 1.0"/></material>
  <material name="link_blue"><color rgba="0.16 0.44 0.78 1.0"/></material>
  <material name="joint_dark"><color rgba="0.15 0.15 0.15 1.0"/></material>

  <link name="world"/>

  <link name="base">
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.05"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <joint name="base_fixed" type="fixed">
    <parent link="world"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- link 1: vertical column of height l1 = 0.3 m -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="5.022"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.3"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="150" velocity="3.0"/>
  </joint>

  <!-- link 2: l2 = 0.29 m along its x axis, point mass m2 at r2 = 0.145 m -->
  <link name="link2">
    <inertial>
      <origin xyz="0.145 0 0" rpy="0 0 0"/>
      <mass value="10.764"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="joint_dark"/>
    </visual>
    <visual>
      <origin xyz="0.145 0 0" rpy="0 0 0"/>
      <geometry><box size="0.29 0.05 0.05"/></geometry>
      <material name="link_orange"/>
    </visual>
  </link>

  <!-- joint 2 axis -y: positive q2 lifts link 2 above the horizontal -->
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707963" upper="1.5707963" effort="150" velocity="3.0"/>
  </joint>

  <!-- link 3: l3 = 0.121 m along its x axis, point mass m3 at r3 = 0.0605 m -->
  <link name="link3">
    <inertial>
      <origin xyz="0.0605 0 0" rpy="0 0 0"/>
      <mass value="10.386"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.08"/></geometry>
      <material name="joint_dark"/>
    </visual>
    <visual>
      <origin xyz="0.0605 0 0" rpy="0 0 0"/>
      <geometry><box size="0.121 0.04 0.04"/></geometry>
      <material name="link_blue"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.29 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="2.6" effort="150" velocity="3.0"/>
  </joint>

  <link name="tool"/>
  <joint name="tool_fixed" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0.121 0 0" rpy="0 0 0"/>
  </joint>

  <!-- Rotor (pseudo-) inertias of the paper, as Pinocchio armature. -->
  <transmission name="joint1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint1_motor">
      <drake:rotor_inertia value="5.04"/>
      <drake:gear_ratio value="1.0"/>
    </actuator>
  </transmission>
  <transmission name="joint2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint2"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint2_motor">
      <drake:rotor_inertia value="10.99"/>
      <drake:gear_ratio value="1.0"/>
    </actuator>
  </transmission>
  <transmission name="joint3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint3"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="joint3_motor">
      <drake:rotor_inertia value="10.54"/>
      <drake:gear_ratio value="1.0"/>
    </actuator>
  </transmission>
</robot>
