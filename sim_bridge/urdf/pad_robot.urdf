<?xml version="1.0"?>
<!-- The robot of paper 001, Fig. 6: three actuators in series, translation along y and z and a
     rotation about x, carrying the 40-tactel pad (Fig. 5) face down. World frame: x across the
     object, y along it (the beads' direction), z up; the object's top lies at z = 0 and the pad
     face starts 10 mm above it (joint z at 0). Masses and limits: small linear stages and a
     rotary stage. -->
<robot name="pad_robot">
  <link name="base_link">
    <inertial>
      <mass value="5.0"/>
      <origin xyz="0 0 0.3"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="y_stage">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="z_stage">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="roll_stage">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <!-- the pad: a 25 mm (x) by 40 mm (y) elastomer block, 5 mm thick; its face is pad_face -->
  <link name="pad">
    <inertial>
      <mass value="0.05"/>
      <origin xyz="0 0 -0.0025"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0025"/>
      <geometry><box size="0.025 0.040 0.005"/></geometry>
      <material name="elastomer"><color rgba="0.9 0.6 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0025"/>
      <geometry><box size="0.025 0.040 0.005"/></geometry>
    </collision>
  </link>
  <link name="pad_face">
    <inertial>
      <mass value="0.001"/>
      <inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/>
    </inertial>
  </link>

  <joint name="pad_y" type="prismatic">
    <parent link="base_link"/>
    <child link="y_stage"/>
    <origin xyz="0 0 0.015"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.02" upper="0.20" effort="200" velocity="0.05"/>
  </joint>
  <joint name="pad_z" type="prismatic">
    <parent link="y_stage"/>
    <child link="z_stage"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.015" upper="0.030" effort="200" velocity="0.02"/>
  </joint>
  <joint name="pad_roll" type="revolute">
    <parent link="z_stage"/>
    <child link="roll_stage"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.35" upper="0.35" effort="20" velocity="0.5"/>
  </joint>
  <joint name="pad_mount" type="fixed">
    <parent link="roll_stage"/>
    <child link="pad"/>
  </joint>
  <joint name="pad_face_joint" type="fixed">
    <parent link="pad"/>
    <child link="pad_face"/>
    <origin xyz="0 0 -0.005"/>
  </joint>
</robot>
