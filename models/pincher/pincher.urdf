<?xml version="1.0"?>
<!-- PhantomX Pincher, the same kinematics as pincher.xml (for ROS users). Frames: base_link on
     the table top, +x forward, +z up; q = 0 points the arm straight up. Primitive geometry. -->
<robot name="phantomx_pincher">
  <material name="servo"><color rgba="0.12 0.12 0.12 1"/></material>
  <material name="bracket"><color rgba="0.75 0.75 0.78 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.03"/><mass value="0.15"/>
      <inertia ixx="2e-4" iyy="2e-4" izz="2e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0405"/><geometry><box size="0.1 0.1 0.081"/></geometry>
      <material name="servo"/></visual>
    <collision><origin xyz="0 0 0.0405"/><geometry><box size="0.1 0.1 0.081"/></geometry></collision>
  </link>
  <link name="pan_link">
    <inertial><origin xyz="0 0 0.025"/><mass value="0.07"/>
      <inertia ixx="3e-5" iyy="3e-5" izz="2e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.025"/><geometry><box size="0.04 0.032 0.04"/></geometry>
      <material name="servo"/></visual>
  </link>
  <joint name="pan" type="revolute">
    <parent link="base_link"/><child link="pan_link"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-2.617" upper="2.617" effort="1.5" velocity="1.571"/>
  </joint>
  <link name="shoulder_link">
    <inertial><origin xyz="0 0 0.06"/><mass value="0.075"/>
      <inertia ixx="8e-5" iyy="8e-5" izz="1.5e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.045"/><geometry><box size="0.024 0.044 0.08"/></geometry>
      <material name="bracket"/></visual>
    <collision><origin xyz="0 0 0.0525"/><geometry><cylinder radius="0.018" length="0.065"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="pan_link"/><child link="shoulder_link"/><origin xyz="0 0 0.04"/>
    <axis xyz="0 1 0"/><limit lower="-2.2" upper="2.16" effort="1.5" velocity="1.571"/>
  </joint>
  <link name="elbow_link">
    <inertial><origin xyz="0 0 0.06"/><mass value="0.075"/>
      <inertia ixx="8e-5" iyy="8e-5" izz="1.5e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.045"/><geometry><box size="0.024 0.044 0.08"/></geometry>
      <material name="bracket"/></visual>
    <collision><origin xyz="0 0 0.0525"/><geometry><cylinder radius="0.018" length="0.065"/></geometry></collision>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="shoulder_link"/><child link="elbow_link"/><origin xyz="0 0 0.105"/>
    <axis xyz="0 1 0"/><limit lower="-2.42" upper="2.38" effort="1.5" velocity="1.571"/>
  </joint>
  <link name="wrist_link">
    <inertial><origin xyz="0 0 0.04"/><mass value="0.08"/>
      <inertia ixx="5e-5" iyy="5e-5" izz="1.5e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.045"/><geometry><box size="0.04 0.032 0.024"/></geometry>
      <material name="servo"/></visual>
    <collision><origin xyz="0 0 0.04"/><geometry><box size="0.04 0.04 0.04"/></geometry></collision>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="elbow_link"/><child link="wrist_link"/><origin xyz="0 0 0.105"/>
    <axis xyz="0 1 0"/><limit lower="-1.72" upper="1.68" effort="1.5" velocity="1.571"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_fixed" type="fixed">
    <parent link="wrist_link"/><child link="tool"/><origin xyz="0 0 0.085"/>
  </joint>
  <link name="finger_left">
    <inertial><origin xyz="0 0.004 -0.008"/><mass value="0.01"/>
      <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0.0015 0"/><geometry><box size="0.008 0.003 0.014"/></geometry>
      <material name="servo"/></visual>
    <collision><origin xyz="0 0.0015 0"/><geometry><box size="0.008 0.003 0.014"/></geometry></collision>
  </link>
  <joint name="finger_left" type="prismatic">
    <parent link="wrist_link"/><child link="finger_left"/><origin xyz="0 0 0.085"/>
    <axis xyz="0 1 0"/><limit lower="0.001" upper="0.0155" effort="1.0" velocity="0.05"/>
  </joint>
  <link name="finger_right">
    <inertial><origin xyz="0 -0.004 -0.008"/><mass value="0.01"/>
      <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 -0.0015 0"/><geometry><box size="0.008 0.003 0.014"/></geometry>
      <material name="servo"/></visual>
    <collision><origin xyz="0 -0.0015 0"/><geometry><box size="0.008 0.003 0.014"/></geometry></collision>
  </link>
  <joint name="finger_right" type="prismatic">
    <parent link="wrist_link"/><child link="finger_right"/><origin xyz="0 0 0.085"/>
    <axis xyz="0 -1 0"/><limit lower="0.001" upper="0.0155" effort="1.0" velocity="0.05"/>
    <mimic joint="finger_left"/>
  </joint>
</robot>
