<?xml version="1.0"?>
<!-- A SCARA-like arm: two revolute joints about z, a prismatic quill along z (0.2 m stroke), a
     revolute wrist about z. Masses and inertias of a small industrial SCARA; no meshes. -->
<robot name="scara_rrpr">
  <link name="base">
    <inertial><origin xyz="0 0 0.1"/><mass value="5.0"/>
      <inertia ixx="0.05" iyy="0.05" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm1"/><origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="60" velocity="5"/>
  </joint>
  <link name="arm1">
    <inertial><origin xyz="0.125 0 0"/><mass value="3.0"/>
      <inertia ixx="0.004" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="arm1"/><child link="arm2"/><origin xyz="0.25 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="6"/>
  </joint>
  <link name="arm2">
    <inertial><origin xyz="0.1 0 0"/><mass value="2.0"/>
      <inertia ixx="0.002" iyy="0.008" izz="0.008" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="quill" type="prismatic">
    <parent link="arm2"/><child link="shaft"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="0.0" effort="200" velocity="1"/>
  </joint>
  <link name="shaft">
    <inertial><origin xyz="0 0 -0.1"/><mass value="0.8"/>
      <inertia ixx="0.003" iyy="0.003" izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="shaft"/><child link="tool"/><origin xyz="0 0 -0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="8"/>
  </joint>
  <link name="tool">
    <inertial><origin xyz="0 0 -0.02"/><mass value="0.3"/>
      <inertia ixx="0.0002" iyy="0.0002" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>
