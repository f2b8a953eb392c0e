<?xml version="0.0" ?>
<!-- A small quadruped with the XML declaration of pybullet_data/quadruped/minitaur.urdf,
     version "0.0", which libxml2 refuses ("Unsupported version") and Pinocchio (urdfdom,
     TinyXML) reads (spacerobot test model, SI units, of the minitaur's size: a 1.8 kg chassis
     and four legs of a continuous motor joint and a revolute knee each). -->
<robot name="quadruped_version_0_0">
  <link name="base_chassis_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0063" ixy="0.0001" ixz="0" iyy="0.0216" iyz="0" izz="0.0259"/>
    </inertial>
  </link>
  <joint name="motor_front_left_joint" type="continuous">
    <parent link="base_chassis_link"/>
    <child link="motor_front_left_link"/>
    <origin xyz="0.21 0.11 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="motor_front_left_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.241"/>
      <inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.00035" iyz="0" izz="0.00032"/>
    </inertial>
  </link>
  <joint name="knee_front_left_joint" type="revolute">
    <parent link="motor_front_left_link"/>
    <child link="lower_leg_front_left_link"/>
    <origin xyz="0 0.0045 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="10"/>
  </joint>
  <link name="lower_leg_front_left_link">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00017" ixy="0" ixz="0" iyy="0.00017" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
  <joint name="motor_back_left_joint" type="continuous">
    <parent link="base_chassis_link"/>
    <child link="motor_back_left_link"/>
    <origin xyz="-0.21 0.11 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="motor_back_left_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.241"/>
      <inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.00035" iyz="0" izz="0.00032"/>
    </inertial>
  </link>
  <joint name="knee_back_left_joint" type="revolute">
    <parent link="motor_back_left_link"/>
    <child link="lower_leg_back_left_link"/>
    <origin xyz="0 0.0045 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="10"/>
  </joint>
  <link name="lower_leg_back_left_link">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00017" ixy="0" ixz="0" iyy="0.00017" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
  <joint name="motor_front_right_joint" type="continuous">
    <parent link="base_chassis_link"/>
    <child link="motor_front_right_link"/>
    <origin xyz="0.21 -0.11 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="motor_front_right_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.241"/>
      <inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.00035" iyz="0" izz="0.00032"/>
    </inertial>
  </link>
  <joint name="knee_front_right_joint" type="revolute">
    <parent link="motor_front_right_link"/>
    <child link="lower_leg_front_right_link"/>
    <origin xyz="0 0.0045 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="10"/>
  </joint>
  <link name="lower_leg_front_right_link">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00017" ixy="0" ixz="0" iyy="0.00017" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
  <joint name="motor_back_right_joint" type="continuous">
    <parent link="base_chassis_link"/>
    <child link="motor_back_right_link"/>
    <origin xyz="-0.21 -0.11 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="motor_back_right_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.241"/>
      <inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.00035" iyz="0" izz="0.00032"/>
    </inertial>
  </link>
  <joint name="knee_back_right_joint" type="revolute">
    <parent link="motor_back_right_link"/>
    <child link="lower_leg_back_right_link"/>
    <origin xyz="0 0.0045 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="10"/>
  </joint>
  <link name="lower_leg_back_right_link">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00017" ixy="0" ixz="0" iyy="0.00017" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
</robot>
