<?xml version='1.0' encoding='utf-8'?>
<robot name="orbit_panda_beam4">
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
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.041018 -0.00014 0.049974" rpy="0.0 -0.0 0.0"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link0.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link0.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0.0 -0.0 0.0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link1.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link1.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0.0 -0.0 0.0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link2.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link2.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0.0 -0.0 0.0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link3.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link3.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0.0 -0.0 0.0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link4.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link4.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0.0 -0.0 0.0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link5.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link5.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0.0 -0.0 0.0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link6.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link6.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0.0 -0.0 0.0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link7.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link7.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_link8">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
  </link>
  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0.0 0.03" rpy="0.0 -0.0 0.0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0.0" ixz="0.0" iyy="0.0025" iyz="0.0" izz="0.0017"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/hand.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/hand.stl"/>
      </geometry>
    </collision>
  </link>
  <link name="panda_hand_tcp">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
  </link>
  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.015"/>
      <inertia ixx="2.3749999999999997e-06" ixy="0.0" ixz="0.0" iyy="2.3749999999999997e-06" iyz="0.0" izz="7.5e-07"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/finger.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <box size="0.022 0.015 0.02"/>
      </geometry>
      <origin xyz="0.0 0.0185 0.011" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision>
      <geometry>
        <box size="0.022 0.0088 0.0038"/>
      </geometry>
      <origin xyz="0.0 0.0068 0.0022" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision>
      <geometry>
        <box size="0.0175 0.007 0.0235"/>
      </geometry>
      <origin xyz="0.0 0.0159 0.02835" rpy="0.5235987755982988 -0.0 0.0"/>
    </collision>
    <collision>
      <geometry>
        <box size="0.0175 0.0152 0.0185"/>
      </geometry>
      <origin xyz="0.0 0.00758 0.04525" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.015"/>
      <inertia ixx="2.3749999999999997e-06" ixy="0.0" ixz="0.0" iyy="2.3749999999999997e-06" iyz="0.0" izz="7.5e-07"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/finger.dae"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 3.141592653589793"/>
    </visual>
    <collision>
      <geometry>
        <box size="0.022 0.015 0.02"/>
      </geometry>
      <origin xyz="0.0 -0.0185 0.011" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision>
      <geometry>
        <box size="0.022 0.0088 0.0038"/>
      </geometry>
      <origin xyz="0.0 -0.0068 0.0022" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision>
      <geometry>
        <box size="0.0175 0.007 0.0235"/>
      </geometry>
      <origin xyz="0.0 -0.0159 0.02835" rpy="-0.5235987755982988 -0.0 0.0"/>
    </collision>
    <collision>
      <geometry>
        <box size="0.0175 0.0152 0.0185"/>
      </geometry>
      <origin xyz="0.0 -0.00758 0.04525" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_left_root"/>
  <link name="panel_left_seg1">
    <inertial>
      <origin xyz="0.4 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="3.2"/>
      <inertia ixx="0.2161666666666667" ixy="0.0" ixz="0.0" iyy="0.3866666666666667" iyz="0.0" izz="0.17083333333333336"/>
    </inertial>
    <visual name="panel_left_seg1_plate">
      <geometry>
        <box size="0.784 0.025 0.9"/>
      </geometry>
      <origin xyz="0.4 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_left_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_left_seg1_plate">
      <geometry>
        <box size="0.784 0.025 0.9"/>
      </geometry>
      <origin xyz="0.4 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_left_seg2">
    <inertial>
      <origin xyz="0.29999999999999993 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="2.3999999999999995"/>
      <inertia ixx="0.16212499999999996" ixy="0.0" ixz="0.0" iyy="0.23399999999999996" iyz="0.0" izz="0.07212499999999995"/>
    </inertial>
    <visual name="panel_left_seg2_plate">
      <geometry>
        <box size="0.5879999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.29999999999999993 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_left_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_left_seg2_plate">
      <geometry>
        <box size="0.5879999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.29999999999999993 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_left_seg3">
    <inertial>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.5999999999999996"/>
      <inertia ixx="0.10808333333333331" ixy="0.0" ixz="0.0" iyy="0.1293333333333333" iyz="0.0" izz="0.02141666666666665"/>
    </inertial>
    <visual name="panel_left_seg3_plate">
      <geometry>
        <box size="0.3919999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_left_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_left_seg3_plate">
      <geometry>
        <box size="0.3919999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_left_seg4">
    <inertial>
      <origin xyz="0.10000000000000009 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.8000000000000007"/>
      <inertia ixx="0.05404166666666672" ixy="0.0" ixz="0.0" iyy="0.056666666666666726" iyz="0.0" izz="0.0027083333333333404"/>
    </inertial>
    <visual name="panel_left_seg4_plate">
      <geometry>
        <box size="0.19600000000000017 0.025 0.9"/>
      </geometry>
      <origin xyz="0.10000000000000009 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_left_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_left_seg4_plate">
      <geometry>
        <box size="0.19600000000000017 0.025 0.9"/>
      </geometry>
      <origin xyz="0.10000000000000009 0.0 0.0" rpy="0.0 -0.0 0.0"/>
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
      <origin xyz="0.4 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="3.2"/>
      <inertia ixx="0.2161666666666667" ixy="0.0" ixz="0.0" iyy="0.3866666666666667" iyz="0.0" izz="0.17083333333333336"/>
    </inertial>
    <visual name="panel_right_seg1_plate">
      <geometry>
        <box size="0.784 0.025 0.9"/>
      </geometry>
      <origin xyz="0.4 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_right_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_right_seg1_plate">
      <geometry>
        <box size="0.784 0.025 0.9"/>
      </geometry>
      <origin xyz="0.4 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_right_seg2">
    <inertial>
      <origin xyz="0.29999999999999993 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="2.3999999999999995"/>
      <inertia ixx="0.16212499999999996" ixy="0.0" ixz="0.0" iyy="0.23399999999999996" iyz="0.0" izz="0.07212499999999995"/>
    </inertial>
    <visual name="panel_right_seg2_plate">
      <geometry>
        <box size="0.5879999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.29999999999999993 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_right_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_right_seg2_plate">
      <geometry>
        <box size="0.5879999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.29999999999999993 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_right_seg3">
    <inertial>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.5999999999999996"/>
      <inertia ixx="0.10808333333333331" ixy="0.0" ixz="0.0" iyy="0.1293333333333333" iyz="0.0" izz="0.02141666666666665"/>
    </inertial>
    <visual name="panel_right_seg3_plate">
      <geometry>
        <box size="0.3919999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_right_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_right_seg3_plate">
      <geometry>
        <box size="0.3919999999999999 0.025 0.9"/>
      </geometry>
      <origin xyz="0.19999999999999996 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="panel_right_seg4">
    <inertial>
      <origin xyz="0.10000000000000009 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.8000000000000007"/>
      <inertia ixx="0.05404166666666672" ixy="0.0" ixz="0.0" iyy="0.056666666666666726" iyz="0.0" izz="0.0027083333333333404"/>
    </inertial>
    <visual name="panel_right_seg4_plate">
      <geometry>
        <box size="0.19600000000000017 0.025 0.9"/>
      </geometry>
      <origin xyz="0.10000000000000009 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="panel_right_cells">
        <color rgba="0.15 0.25 0.65 1.0"/>
      </material>
    </visual>
    <collision name="panel_right_seg4_plate">
      <geometry>
        <box size="0.19600000000000017 0.025 0.9"/>
      </geometry>
      <origin xyz="0.10000000000000009 0.0 0.0" rpy="0.0 -0.0 0.0"/>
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
  <joint name="bus_to_panda" type="fixed">
    <parent link="bus"/>
    <child link="panda_link0"/>
    <origin xyz="0.6 0.0 0.0" rpy="-3.141592653589793 -1.5707963267948966 0.0"/>
  </joint>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0.0 0.0 0.333" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="87.0" velocity="2.175" lower="-2.8973" upper="2.8973"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="87.0" velocity="2.175" lower="-1.7628" upper="1.7628"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0.0 -0.316 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="87.0" velocity="2.175" lower="-2.8973" upper="2.8973"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="87.0" velocity="2.175" lower="-3.0718" upper="-0.0698"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0.0" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="12.0" velocity="2.61" lower="-2.8973" upper="2.8973"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="12.0" velocity="2.61" lower="-0.0175" upper="3.7525"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="12.0" velocity="2.61" lower="-2.8973" upper="2.8973"/>
    <dynamics damping="0.003" friction="0.0"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0.0 0.0 0.107" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 -0.7853981633974483"/>
    <axis xyz="1.0 0.0 0.0"/>
  </joint>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0.0 0.0 0.1034" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
  </joint>
  <joint name="panda_finger_joint1" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0.0 0.02 0.0584" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="panda_finger_joint2" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0.0 -0.02 0.0584" rpy="0.0 -0.0 0.0"/>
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
    <dynamics damping="0.8327003897019348" friction="0.0"/>
  </joint>
  <joint name="panel_left_bend2" type="revolute">
    <parent link="panel_left_seg1"/>
    <child link="panel_left_seg2"/>
    <origin xyz="0.8 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.2301540266257635" friction="0.0"/>
  </joint>
  <joint name="panel_left_bend3" type="revolute">
    <parent link="panel_left_seg2"/>
    <child link="panel_left_seg3"/>
    <origin xyz="0.5999999999999999 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.0904252659256402" friction="0.0"/>
  </joint>
  <joint name="panel_left_bend4" type="revolute">
    <parent link="panel_left_seg3"/>
    <child link="panel_left_seg4"/>
    <origin xyz="0.3999999999999999 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.02483185924130531" friction="0.0"/>
  </joint>
  <joint name="panel_left_tip_joint" type="fixed">
    <parent link="panel_left_seg4"/>
    <child link="panel_left_tip"/>
    <origin xyz="0.20000000000000018 0.0 0.0" rpy="0.0 -0.0 0.0"/>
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
    <dynamics damping="0.8327003897019348" friction="0.0"/>
  </joint>
  <joint name="panel_right_bend2" type="revolute">
    <parent link="panel_right_seg1"/>
    <child link="panel_right_seg2"/>
    <origin xyz="0.8 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.2301540266257635" friction="0.0"/>
  </joint>
  <joint name="panel_right_bend3" type="revolute">
    <parent link="panel_right_seg2"/>
    <child link="panel_right_seg3"/>
    <origin xyz="0.5999999999999999 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.0904252659256402" friction="0.0"/>
  </joint>
  <joint name="panel_right_bend4" type="revolute">
    <parent link="panel_right_seg3"/>
    <child link="panel_right_seg4"/>
    <origin xyz="0.3999999999999999 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="10.0" lower="-0.5" upper="0.5"/>
    <dynamics damping="0.02483185924130531" friction="0.0"/>
  </joint>
  <joint name="panel_right_tip_joint" type="fixed">
    <parent link="panel_right_seg4"/>
    <child link="panel_right_tip"/>
    <origin xyz="0.20000000000000018 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
</robot>
