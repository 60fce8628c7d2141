<?xml version='1.0' encoding='utf-8'?>
<robot name="paper_robot">
  <link name="base">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="8.17"/>
      <inertia ixx="0.08850833333333334" ixy="0.0" ixz="0.0" iyy="0.08850833333333334" iyz="0.0" izz="0.12254999999999999"/>
    </inertial>
    <visual name="base_body">
      <geometry>
        <box size="0.3 0.3 0.2"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="base">
        <color rgba="0.55 0.57 0.6 1.0"/>
      </material>
    </visual>
    <visual name="shoulder_bracket">
      <geometry>
        <box size="0.04 0.07 0.02"/>
      </geometry>
      <origin xyz="0.1 -0.185 -0.09000000000000001" rpy="0.0 -0.0 0.0"/>
      <material name="base">
        <color rgba="0.55 0.57 0.6 1.0"/>
      </material>
    </visual>
    <visual name="shoulder_column">
      <geometry>
        <cylinder radius="0.016" length="0.056"/>
      </geometry>
      <origin xyz="0.1 -0.2 -0.052000000000000005" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
    <collision name="base_body">
      <geometry>
        <box size="0.3 0.3 0.2"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision name="shoulder_bracket">
      <geometry>
        <box size="0.04 0.07 0.02"/>
      </geometry>
      <origin xyz="0.1 -0.185 -0.09000000000000001" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="appendage_link1">
    <inertial>
      <origin xyz="0.048 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.011200000000000002"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="8.6016e-06" iyz="0.0" izz="8.6016e-06"/>
    </inertial>
    <visual name="appendage_beam1">
      <geometry>
        <box size="0.096 0.006 0.03"/>
      </geometry>
      <origin xyz="0.048 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel">
        <color rgba="0.2 0.35 0.8 1.0"/>
      </material>
    </visual>
    <collision name="appendage_beam1">
      <geometry>
        <box size="0.096 0.006 0.03"/>
      </geometry>
      <origin xyz="0.048 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="appendage_seg1_end">
    <visual name="appendage_seg1_end_hinge">
      <geometry>
        <cylinder radius="0.004" length="0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
  </link>
  <link name="appendage_link2">
    <inertial>
      <origin xyz="0.039 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.0091"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="4.6137e-06" iyz="0.0" izz="4.6137e-06"/>
    </inertial>
    <visual name="appendage_beam2">
      <geometry>
        <box size="0.078 0.006 0.03"/>
      </geometry>
      <origin xyz="0.039 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel">
        <color rgba="0.2 0.35 0.8 1.0"/>
      </material>
    </visual>
    <collision name="appendage_beam2">
      <geometry>
        <box size="0.078 0.006 0.03"/>
      </geometry>
      <origin xyz="0.039 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="appendage_seg2_end">
    <visual name="appendage_seg2_end_hinge">
      <geometry>
        <cylinder radius="0.004" length="0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
  </link>
  <link name="appendage_link3">
    <inertial>
      <origin xyz="0.030000000000000002 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.007000000000000001"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="2.1000000000000002e-06" iyz="0.0" izz="2.1000000000000002e-06"/>
    </inertial>
    <visual name="appendage_beam3">
      <geometry>
        <box size="0.06 0.006 0.03"/>
      </geometry>
      <origin xyz="0.03 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel">
        <color rgba="0.2 0.35 0.8 1.0"/>
      </material>
    </visual>
    <collision name="appendage_beam3">
      <geometry>
        <box size="0.06 0.006 0.03"/>
      </geometry>
      <origin xyz="0.03 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="appendage_seg3_end">
    <visual name="appendage_seg3_end_hinge">
      <geometry>
        <cylinder radius="0.004" length="0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
  </link>
  <link name="appendage_link4">
    <inertial>
      <origin xyz="0.021 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.004900000000000001"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="7.203000000000001e-07" iyz="0.0" izz="7.203000000000001e-07"/>
    </inertial>
    <visual name="appendage_beam4">
      <geometry>
        <box size="0.042 0.006 0.03"/>
      </geometry>
      <origin xyz="0.021 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel">
        <color rgba="0.2 0.35 0.8 1.0"/>
      </material>
    </visual>
    <collision name="appendage_beam4">
      <geometry>
        <box size="0.042 0.006 0.03"/>
      </geometry>
      <origin xyz="0.021 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="appendage_seg4_end">
    <visual name="appendage_seg4_end_hinge">
      <geometry>
        <cylinder radius="0.004" length="0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
  </link>
  <link name="appendage_link5">
    <inertial>
      <origin xyz="0.023895910780669164 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.32280000000000003"/>
      <inertia ixx="8.533333333333335e-05" ixy="0.0" ixz="0.0" iyy="8.586743593556385e-05" iyz="0.0" izz="8.586743593556385e-05"/>
    </inertial>
    <visual name="appendage_beam5">
      <geometry>
        <box size="0.02400000000000002 0.006 0.03"/>
      </geometry>
      <origin xyz="0.01200000000000001 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel">
        <color rgba="0.2 0.35 0.8 1.0"/>
      </material>
    </visual>
    <collision name="appendage_beam5">
      <geometry>
        <box size="0.02400000000000002 0.006 0.03"/>
      </geometry>
      <origin xyz="0.01200000000000001 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="appendage_tip">
    <visual name="tip_mass">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="tip">
        <color rgba="0.85 0.1 0.1 1.0"/>
      </material>
    </visual>
    <collision name="tip_mass">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.06 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.555"/>
      <inertia ixx="0.00014800000000000002" ixy="0.0" ixz="0.0" iyy="0.0007400000000000001" iyz="0.0" izz="0.0007400000000000001"/>
    </inertial>
    <visual name="link1_body">
      <geometry>
        <box size="0.12 0.024 0.024"/>
      </geometry>
      <origin xyz="0.06 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="link">
        <color rgba="0.95 0.55 0.1 1.0"/>
      </material>
    </visual>
    <visual name="link1_motor">
      <geometry>
        <cylinder radius="0.02" length="0.048"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
    <collision name="link1_body">
      <geometry>
        <box size="0.12 0.024 0.024"/>
      </geometry>
      <origin xyz="0.06 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.06 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.621"/>
      <inertia ixx="0.00016560000000000001" ixy="0.0" ixz="0.0" iyy="0.0008280000000000001" iyz="0.0" izz="0.0008280000000000001"/>
    </inertial>
    <visual name="link2_body">
      <geometry>
        <box size="0.12 0.024 0.024"/>
      </geometry>
      <origin xyz="0.06 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="link">
        <color rgba="0.95 0.55 0.1 1.0"/>
      </material>
    </visual>
    <visual name="link2_motor">
      <geometry>
        <cylinder radius="0.02" length="0.048"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
    <collision name="link2_body">
      <geometry>
        <box size="0.12 0.024 0.024"/>
      </geometry>
      <origin xyz="0.06 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.0335 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.267"/>
      <inertia ixx="7.120000000000001e-05" ixy="0.0" ixz="0.0" iyy="0.00013548025000000003" iyz="0.0" izz="0.00013548025000000003"/>
    </inertial>
    <visual name="link3_body">
      <geometry>
        <box size="0.067 0.024 0.024"/>
      </geometry>
      <origin xyz="0.0335 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="link">
        <color rgba="0.95 0.55 0.1 1.0"/>
      </material>
    </visual>
    <visual name="link3_motor">
      <geometry>
        <cylinder radius="0.02" length="0.048"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
    <collision name="link3_body">
      <geometry>
        <box size="0.067 0.024 0.024"/>
      </geometry>
      <origin xyz="0.0335 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="end_point">
    <visual name="end_point_marker">
      <geometry>
        <sphere radius="0.012"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="end_point">
        <color rgba="0.1 0.75 0.2 1.0"/>
      </material>
    </visual>
  </link>
  <joint name="appendage_joint1" type="revolute">
    <parent link="base"/>
    <child link="appendage_link1"/>
    <origin xyz="0.15 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="10.0" lower="-1.0" upper="1.0"/>
  </joint>
  <joint name="appendage_seg1_end_joint" type="fixed">
    <parent link="appendage_link1"/>
    <child link="appendage_seg1_end"/>
    <origin xyz="0.096 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="appendage_joint2" type="revolute">
    <parent link="appendage_link1"/>
    <child link="appendage_link2"/>
    <origin xyz="0.096 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="10.0" lower="-1.0" upper="1.0"/>
  </joint>
  <joint name="appendage_seg2_end_joint" type="fixed">
    <parent link="appendage_link2"/>
    <child link="appendage_seg2_end"/>
    <origin xyz="0.078 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="appendage_joint3" type="revolute">
    <parent link="appendage_link2"/>
    <child link="appendage_link3"/>
    <origin xyz="0.078 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="10.0" lower="-1.0" upper="1.0"/>
  </joint>
  <joint name="appendage_seg3_end_joint" type="fixed">
    <parent link="appendage_link3"/>
    <child link="appendage_seg3_end"/>
    <origin xyz="0.06 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="appendage_joint4" type="revolute">
    <parent link="appendage_link3"/>
    <child link="appendage_link4"/>
    <origin xyz="0.06 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="10.0" lower="-1.0" upper="1.0"/>
  </joint>
  <joint name="appendage_seg4_end_joint" type="fixed">
    <parent link="appendage_link4"/>
    <child link="appendage_seg4_end"/>
    <origin xyz="0.042 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="appendage_joint5" type="revolute">
    <parent link="appendage_link4"/>
    <child link="appendage_link5"/>
    <origin xyz="0.042 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10.0" velocity="10.0" lower="-1.0" upper="1.0"/>
  </joint>
  <joint name="appendage_tip_joint" type="fixed">
    <parent link="appendage_link5"/>
    <child link="appendage_tip"/>
    <origin xyz="0.02400000000000002 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="arm_joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0.1 -0.2 0.0" rpy="0.0 -0.0 3.141592653589793"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="5.0" velocity="3.0" lower="-4.71238898038469" upper="4.71238898038469"/>
  </joint>
  <joint name="arm_joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.12 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="5.0" velocity="3.0" lower="-4.71238898038469" upper="4.71238898038469"/>
  </joint>
  <joint name="arm_joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.12 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="5.0" velocity="3.0" lower="-4.71238898038469" upper="4.71238898038469"/>
  </joint>
  <joint name="end_point_joint" type="fixed">
    <parent link="link3"/>
    <child link="end_point"/>
    <origin xyz="0.067 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="base">
    <color rgba="0.55 0.57 0.6 1.0"/>
  </material>
  <material name="link">
    <color rgba="0.95 0.55 0.1 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.15 0.15 0.18 1.0"/>
  </material>
  <material name="panel">
    <color rgba="0.2 0.35 0.8 1.0"/>
  </material>
  <material name="tip">
    <color rgba="0.85 0.1 0.1 1.0"/>
  </material>
  <material name="end_point">
    <color rgba="0.1 0.75 0.2 1.0"/>
  </material>
</robot>
