<?xml version="1.0"?>
<robot name="branched">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="left_upper">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="left_hand">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="right_slider">
    <inertial>
      <origin xyz="0 0.1 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="torso_yaw" type="revolute">
    <parent link="base"/>
    <child link="torso"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  <joint name="left_shoulder" type="revolute">
    <parent link="torso"/>
    <child link="left_upper"/>
    <origin xyz="0 0.2 0.3" rpy="0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/><dynamics damping="0.5" friction="0.1"/>
  </joint>
  <joint name="left_wrist_fixed" type="fixed">
    <parent link="left_upper"/>
    <child link="left_hand"/>
    <origin xyz="0.3 0 0" rpy="0 0.5 0"/>
    <axis xyz="0 0 1"/>
    
  </joint>
  <joint name="right_slide" type="prismatic">
    <parent link="torso"/>
    <child link="right_slider"/>
    <origin xyz="0 -0.2 0.3" rpy="0 0 0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  <joint name="right_spin" type="continuous">
    <parent link="right_slider"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.1 0" rpy="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    
  </joint>
</robot>
