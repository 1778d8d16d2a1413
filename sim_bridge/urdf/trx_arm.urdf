<?xml version="1.0"?>
<!-- Anthropomorphic 7-DoF arm like the TRX-Arm of paper 000 (Fig. 2): 3-DoF shoulder, 1-DoF elbow,
     3-DoF wrist (forearm roll, wrist pitch, wrist yaw), human-like link lengths.
     Zero configuration: upper arm hanging down, forearm pointing forward (+x) and level, ventral
     surface (the skin) facing up (+z). The skin lies on the top face of forearm_link between
     joint 5 (forearm_roll) and joint 6 (wrist_pitch); frame forearm_skin is its surface frame:
     x along the forearm from the elbow axis, z the outward normal. Used by PyBullet (sim_bridge)
     and pinocchio (IK) alike. -->
<robot name="trx_arm">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
  <material name="skin"><color rgba="0.05 0.05 0.05 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="1.73333" ixy="0" ixz="0" iyy="1.73333" iyz="0" izz="0.133333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 1.0"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 1.0"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_pitch_link"/>
    <origin xyz="0 0 1.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="1.0" velocity="3.0" effort="80"/>
    <dynamics damping="0.5" friction="0.0"/>
  </joint>
  <link name="shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000533333" iyz="0" izz="0.000533333"/>
    </inertial>
  </link>
  <joint name="shoulder_roll" type="revolute">
    <parent link="shoulder_pitch_link"/>
    <child link="shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5" upper="1.5" velocity="3.0" effort="80"/>
    <dynamics damping="0.5" friction="0.0"/>
  </joint>
  <link name="shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000533333" iyz="0" izz="0.000533333"/>
    </inertial>
  </link>
  <joint name="upper_arm_yaw" type="revolute">
    <parent link="shoulder_roll_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" velocity="3.0" effort="60"/>
    <dynamics damping="0.5" friction="0.0"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01545" ixy="0" ixz="0" iyy="0.01545" iyz="0" izz="0.0009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.26"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.26"/></geometry>
    </collision>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="elbow_link"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="2.0" velocity="4.0" effort="60"/>
    <dynamics damping="0.5" friction="0.0"/>
  </joint>
  <link name="elbow_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000125" ixy="0" ixz="0" iyy="0.000125" iyz="0" izz="0.000125"/>
    </inertial>
  </link>
  <joint name="forearm_roll" type="revolute">
    <parent link="elbow_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5" upper="1.5" velocity="5.0" effort="30"/>
    <dynamics damping="0.5" friction="0.0"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0.135 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00089" ixy="0" ixz="0" iyy="0.00754" iyz="0" izz="0.00793"/>
    </inertial>
    <visual>
      <origin xyz="0.135 0 0" rpy="0 0 0"/>
      <geometry><box size="0.27 0.08 0.05"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.135 0 0" rpy="0 0 0"/>
      <geometry><box size="0.27 0.08 0.05"/></geometry>
    </collision>
  </link>
  <joint name="forearm_skin_joint" type="fixed">
    <parent link="forearm_link"/>
    <child link="forearm_skin"/>
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
  </joint>
  <link name="forearm_skin">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
    <visual>
      <origin xyz="0.1325 0 -0.0005" rpy="0 0 0"/>
      <geometry><box size="0.225 0.08 0.001"/></geometry>
      <material name="skin"/>
    </visual>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="0.27 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" velocity="5.0" effort="15"/>
    <dynamics damping="0.5" friction="0.0"/>
  </joint>
  <link name="wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5.33333e-05" ixy="0" ixz="0" iyy="5.33333e-05" iyz="0" izz="5.33333e-05"/>
    </inertial>
  </link>
  <joint name="wrist_yaw" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="hand_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" velocity="5.0" effort="15"/>
    <dynamics damping="0.5" friction="0.0"/>
  </joint>
  <link name="hand_link">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000304167" ixy="0" ixz="0" iyy="0.000375" iyz="0" izz="0.000604167"/>
    </inertial>
    <visual>
      <origin xyz="0.055 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.08 0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.055 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.08 0.03"/></geometry>
    </collision>
  </link>
</robot>
