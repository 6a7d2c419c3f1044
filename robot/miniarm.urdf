<?xml version="1.0"?>
<!--
  MiniARM: a desk-sized 7-DOF serial manipulator with revolute joints, after the
  custom-built MiniARM of the NGPCA sequence-learning paper (section 4).

  Joint layout (zero configuration: the arm points straight up, +z):
    joint1 base yaw (z)  joint2 shoulder pitch (y)  joint3 upper-arm roll (z)
    joint4 elbow pitch (y)  joint5 forearm roll (z)  joint6 wrist pitch (y)
    joint7 wrist roll (z)  ee_joint fixed -> ee_link (the pen tip)
  Shoulder 0.15 m above the base; shoulder-elbow 0.20 m, elbow-wrist 0.18 m,
  wrist-tip 0.07 m: the tip reaches 0.45 m from the shoulder.
  The elbow bends one way only (5 to 145 deg): no elbow flip, and the stretched-out
  singularity (elbow straight, q4 = 0) lies just outside its limits.
  Geometry is primitives only (cylinders, spheres) with material colours; SI units.
-->
<robot name="miniarm">
  <material name="dark">
    <color rgba="0.18 0.19 0.21 1"/>
  </material>
  <material name="grey">
    <color rgba="0.55 0.56 0.58 1"/>
  </material>
  <material name="orange">
    <color rgba="0.96 0.47 0.12 1"/>
  </material>
  <material name="white">
    <color rgba="0.92 0.92 0.9 1"/>
  </material>
  <material name="red">
    <color rgba="0.86 0.12 0.12 1"/>
  </material>
  <!-- base: foot plate and pedestal on the desk (z = 0) -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0022875" ixy="0" ixz="0" iyy="0.0022875" iyz="0" izz="0.003675"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.02"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.02"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.04"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="12" velocity="2"/>
  </joint>
  <!-- shoulder column, turns about z -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000645" ixy="0" ixz="0" iyy="0.000645" iyz="0" izz="0.00048"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.09"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="2.0071" effort="12" velocity="2"/>
  </joint>
  <!-- shoulder housing (pitch about y) and the lower upper arm -->
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000753125" ixy="0" ixz="0" iyy="0.000753125" iyz="0" izz="0.00030625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.042" length="0.09"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.042" length="0.09"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.08"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="8" velocity="2.5"/>
  </joint>
  <!-- upper arm, rolls about its own axis -->
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00057" ixy="0" ixz="0" iyy="0.00057" iyz="0" izz="0.00018"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.12"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0873" upper="2.5307" effort="8" velocity="2.5"/>
  </joint>
  <!-- elbow housing (pitch about y) and the lower forearm -->
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.000370417" ixy="0" ixz="0" iyy="0.000370417" iyz="0" izz="0.0001575"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.036" length="0.08"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.036" length="0.08"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.026" length="0.08"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.026" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9671" upper="2.9671" effort="4" velocity="3"/>
  </joint>
  <!-- forearm, rolls about its own axis -->
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003007" ixy="0" ixz="0" iyy="0.0003007" iyz="0" izz="0.0001014"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.026" length="0.1"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.026" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="2.0944" effort="4" velocity="3"/>
  </joint>
  <!-- wrist housing (pitch about y) -->
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000115417" ixy="0" ixz="0" iyy="9e-05" iyz="0" izz="0.000115417"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.03" length="0.065"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.03" length="0.065"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.022" length="0.03"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.022" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543" upper="3.0543" effort="2" velocity="3"/>
  </joint>
  <!-- wrist flange and pen, roll about z -->
  <link name="link7">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="2.33333e-05" ixy="0" ixz="0" iyy="2.33333e-05" iyz="0" izz="2e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="0.024" length="0.012"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="0.024" length="0.012"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.026" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.028"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.026" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.028"/></geometry>
    </collision>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="link7"/>
    <child link="ee_link"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
  </joint>
  <!-- end effector: the pen tip (its origin is the EE position) -->
  <link name="ee_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="1.28e-07" ixy="0" ixz="0" iyy="1.28e-07" iyz="0" izz="1.28e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
      <material name="red"/>
    </visual>
  </link>
</robot>
