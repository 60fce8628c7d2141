<?xml version='1.0' encoding='utf-8'?>
<robot name="orbit_ur5_beam2">
  <link name="bus">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="300.0"/>
      <inertia ixx="50.0" ixy="0.0" ixz="0.0" iyy="61.0" iyz="0.0" izz="61.0"/>
    </inertial>
    <visual name="bus_body">
      <geometry>
        <box size="1.2 1.0 1.0"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="bus_foil">
        <color rgba="0.85 0.68 0.25 1.0"/>
      </material>
    </visual>
    <collision name="bus_body">
      <geometry>
        <box size="1.2 1.0 1.0"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="base_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00443333156" ixy="0.0" ixz="0.0" iyy="0.00443333156" iyz="0.0" izz="0.0072"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/base.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/base.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="3.7"/>
      <inertia ixx="0.010267495893" ixy="0.0" ixz="0.0" iyy="0.010267495893" iyz="0.0" izz="0.00666"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/shoulder.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/shoulder.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0.0 0.0 0.28" rpy="0.0 -0.0 0.0"/>
      <mass value="8.393"/>
      <inertia ixx="0.22689067591" ixy="0.0" ixz="0.0" iyy="0.22689067591" iyz="0.0" izz="0.0151074"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/upperarm.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/upperarm.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0.0 0.0 0.25" rpy="0.0 -0.0 0.0"/>
      <mass value="2.275"/>
      <inertia ixx="0.049443313556" ixy="0.0" ixz="0.0" iyy="0.049443313556" iyz="0.0" izz="0.004095"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/forearm.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/forearm.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.219"/>
      <inertia ixx="0.111172755531" ixy="0.0" ixz="0.0" iyy="0.111172755531" iyz="0.0" izz="0.21942"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/wrist1.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/wrist1.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.219"/>
      <inertia ixx="0.111172755531" ixy="0.0" ixz="0.0" iyy="0.111172755531" iyz="0.0" izz="0.21942"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/wrist2.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/wrist2.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.1879"/>
      <inertia ixx="0.0171364731454" ixy="0.0" ixz="0.0" iyy="0.0171364731454" iyz="0.0" izz="0.033822"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/wrist3.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/wrist3.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="ee_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <collision>
      <geometry>
        <box size="0.01 0.01 0.01"/>
      </geometry>
      <origin xyz="-0.01 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="base">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
  </link>
  <link name="tool0">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
  </link>
  <link name="panel_left_root"/>
  <link name="panel_left_seg1">
    <inertial>
      <origin xyz="0.8 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="6.4"/>
      <inertia ixx="0.4323333333333334" ixy="0.0" ixz="0.0" iyy="1.7973333333333337" iyz="0.0" izz="1.3656666666666668"/>
    </inertial>
    <visual name="panel_left_seg1_plate">
      <geometry>
        <box size="1.568 0.025 0.9"/>
      </geometry>
      <origin xyz="0.8 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_left_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_left_seg1_plate">
      <geometry>
        <box size="1.568 0.025 0.9"/>
      </geometry>
      <origin xyz="0.8 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_left_seg2">
    <inertial>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.5999999999999996"/>
      <inertia ixx="0.10808333333333331" ixy="0.0" ixz="0.0" iyy="0.1293333333333333" iyz="0.0" izz="0.02141666666666665"/>
    </inertial>
    <visual name="panel_left_seg2_plate">
      <geometry>
        <box size="0.3919999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_left_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_left_seg2_plate">
      <geometry>
        <box size="0.3919999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_left_tip">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="2.0"/>
      <inertia ixx="0.135" ixy="0.0" ixz="0.0" iyy="0.135" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="panel_left_tip_edge">
      <geometry>
        <box size="0.03 0.03 0.9"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_left_edge">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="panel_left_tip_edge">
      <geometry>
        <box size="0.03 0.03 0.9"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_right_root"/>
  <link name="panel_right_seg1">
    <inertial>
      <origin xyz="0.8 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="6.4"/>
      <inertia ixx="0.4323333333333334" ixy="0.0" ixz="0.0" iyy="1.7973333333333337" iyz="0.0" izz="1.3656666666666668"/>
    </inertial>
    <visual name="panel_right_seg1_plate">
      <geometry>
        <box size="1.568 0.025 0.9"/>
      </geometry>
      <origin xyz="0.8 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_right_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_right_seg1_plate">
      <geometry>
        <box size="1.568 0.025 0.9"/>
      </geometry>
      <origin xyz="0.8 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_right_seg2">
    <inertial>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.5999999999999996"/>
      <inertia ixx="0.10808333333333331" ixy="0.0" ixz="0.0" iyy="0.1293333333333333" iyz="0.0" izz="0.02141666666666665"/>
    </inertial>
    <visual name="panel_right_seg2_plate">
      <geometry>
        <box size="0.3919999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_right_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_right_seg2_plate">
      <geometry>
        <box size="0.3919999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_right_tip">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="2.0"/>
      <inertia ixx="0.135" ixy="0.0" ixz="0.0" iyy="0.135" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="panel_right_tip_edge">
      <geometry>
        <box size="0.03 0.03 0.9"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_right_edge">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="panel_right_tip_edge">
      <geometry>
        <box size="0.03 0.03 0.9"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <joint name="bus_to_ur5" type="fixed">
    <parent link="bus"/>
    <child link="base_link"/>
    <origin xyz="0.6 0.0 0.0" rpy="-3.141592653589793 -1.5707963267948966 0.0"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0.0 0.0 0.089159" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="150.0" velocity="3.15" lower="-6.28318530718" upper="6.28318530718"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0.0 0.13585 0.0" rpy="0.0 1.57079632679 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="150.0" velocity="3.15" lower="-6.28318530718" upper="6.28318530718"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0.0 -0.1197 0.425" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="150.0" velocity="3.15" lower="-3.14159265359" upper="3.14159265359"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0.0 0.0 0.39225" rpy="0.0 1.57079632679 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="28.0" velocity="3.2" lower="-6.28318530718" upper="6.28318530718"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0.0 0.093 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="28.0" velocity="3.2" lower="-6.28318530718" upper="6.28318530718"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0.0 0.0 0.09465" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="28.0" velocity="3.2" lower="-6.28318530718" upper="6.28318530718"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="ee_link"/>
    <origin xyz="0.0 0.0823 0.0" rpy="0.0 -0.0 1.57079632679"/>
    <axis xyz="1.0 0.0 0.0"/>
  </joint>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 3.1415926535895866"/>
    <axis xyz="1.0 0.0 0.0"/>
  </joint>
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0.0 0.0823 0.0" rpy="-1.57079632679 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
  </joint>
  <joint name="bus_to_panel_left" type="fixed">
    <parent link="bus"/>
    <child link="panel_left_root"/>
    <origin xyz="0.0 0.6 0.0" rpy="1.5707963267948966 -0.0 1.5707963267948966"/>
  </joint>
  <joint name="panel_left_bend1" type="revolute">
    <parent link="panel_left_root"/>
    <child link="panel_left_seg1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.7726732505122805" friction="0.0"/>
  </joint>
  <joint name="panel_left_bend2" type="revolute">
    <parent link="panel_left_seg1"/>
    <child link="panel_left_seg2"/>
    <origin xyz="1.6 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.039238869240423545" friction="0.0"/>
  </joint>
  <joint name="panel_left_tip_joint" type="fixed">
    <parent link="panel_left_seg2"/>
    <child link="panel_left_tip"/>
    <origin xyz="0.3999999999999999 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="bus_to_panel_right" type="fixed">
    <parent link="bus"/>
    <child link="panel_right_root"/>
    <origin xyz="0.0 -0.6 0.0" rpy="1.5707963267948966 -0.0 -1.5707963267948966"/>
  </joint>
  <joint name="panel_right_bend1" type="revolute">
    <parent link="panel_right_root"/>
    <child link="panel_right_seg1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.7726732505122805" friction="0.0"/>
  </joint>
  <joint name="panel_right_bend2" type="revolute">
    <parent link="panel_right_seg1"/>
    <child link="panel_right_seg2"/>
    <origin xyz="1.6 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.039238869240423545" friction="0.0"/>
  </joint>
  <joint name="panel_right_tip_joint" type="fixed">
    <parent link="panel_right_seg2"/>
    <child link="panel_right_tip"/>
    <origin xyz="0.3999999999999999 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
</robot>
