<?xml version="1.0"?>
<!-- A small free-flying body with a three-joint arm and two grippers whose fingers are mimic
     joints, as grippers ship (spacerobot test model, SI units): a Robotiq-style linkage
     (one revolute master, one follower with multiplier -1 beside it and one with an offset
     on the master's own link) and a parallel-jaw pair (a prismatic master and a follower
     with multiplier 0.5 and an offset); a TCP frame with a zero-mass <inertial>. -->
<robot name="gripper_mimic">
  <link name="body">
    <inertial>
      <origin xyz="0.01 0 0.02" rpy="0 0 0"/>
      <mass value="60.0"/>
      <inertia ixx="3.1" ixy="0.05" ixz="0" iyy="2.9" iyz="0.02" izz="3.4"/>
    </inertial>
  </link>
  <joint name="arm_joint_1" type="revolute">
    <parent link="body"/>
    <child link="arm_link_1"/>
    <origin xyz="0.4 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/>
  </joint>
  <link name="arm_link_1">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/>
    <child link="arm_link_2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/>
  </joint>
  <link name="arm_link_2">
    <inertial>
      <origin xyz="0.12 0 0.01" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/>
    <child link="hand"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0014"/>
    </inertial>
  </link>
  <joint name="finger_joint" type="revolute">
    <parent link="hand"/>
    <child link="left_outer_knuckle"/>
    <origin xyz="0.1 0.03 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.8" effort="10" velocity="2"/>
  </joint>
  <link name="left_outer_knuckle">
    <inertial>
      <origin xyz="0.02 0.01 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.00004"/>
    </inertial>
  </link>
  <joint name="left_inner_finger_joint" type="revolute">
    <parent link="left_outer_knuckle"/>
    <child link="left_inner_finger"/>
    <origin xyz="0.04 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8" upper="0.8" effort="10" velocity="2"/>
    <mimic joint="finger_joint" multiplier="-1" offset="0.1"/>
  </joint>
  <link name="left_inner_finger">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00002"/>
    </inertial>
  </link>
  <joint name="right_outer_knuckle_joint" type="revolute">
    <parent link="hand"/>
    <child link="right_outer_knuckle"/>
    <origin xyz="0.1 -0.03 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8" upper="0" effort="10" velocity="2"/>
    <mimic joint="finger_joint" multiplier="-1"/>
  </joint>
  <link name="right_outer_knuckle">
    <inertial>
      <origin xyz="0.02 -0.01 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.00004"/>
    </inertial>
  </link>
  <joint name="tcp_joint" type="fixed">
    <parent link="hand"/>
    <child link="tcp"/>
    <origin xyz="0.17 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tcp">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="jaw_mount" type="fixed">
    <parent link="body"/>
    <child link="jaw_base"/>
    <origin xyz="-0.4 0 0.1" rpy="0 0 3.141592653589793"/>
  </joint>
  <link name="jaw_base">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0009" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.0007"/>
    </inertial>
  </link>
  <joint name="jaw_finger_joint1" type="prismatic">
    <parent link="jaw_base"/>
    <child link="jaw_left_finger"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <link name="jaw_left_finger">
    <inertial>
      <origin xyz="0 0.01 0.02" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="0.000003" ixy="0" ixz="0" iyy="0.000003" iyz="0" izz="0.000001"/>
    </inertial>
  </link>
  <joint name="jaw_finger_joint2" type="prismatic">
    <parent link="jaw_base"/>
    <child link="jaw_right_finger"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="jaw_finger_joint1" multiplier="0.5" offset="0.005"/>
  </joint>
  <link name="jaw_right_finger">
    <inertial>
      <origin xyz="0 -0.01 0.02" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="0.000003" ixy="0" ixz="0" iyy="0.000003" iyz="0" izz="0.000001"/>
    </inertial>
  </link>
</robot>
