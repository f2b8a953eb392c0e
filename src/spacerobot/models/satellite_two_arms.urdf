<?xml version="1.0"?>
<!-- A 500 kg satellite with two 6-joint arms and a sensor boom (spacerobot test model).
     SI units. A kinematic tree: the boom branches from the middle of the left arm
     (link 3); the left wrist has continuous joints, the right arm a prismatic
     (telescoping) joint; mounts and the boom camera are fixed (merged). -->
<robot name="satellite_two_arms">
  <!-- satellite bus: 500 kg, 2.0 x 1.8 x 1.6 m box, CoM slightly off the geometric centre -->
  <link name="satellite">
    <inertial>
      <origin xyz="0.02 -0.01 0.03" rpy="0 0 0"/>
      <mass value="500.0"/>
      <inertia ixx="241.7" ixy="2.5" ixz="-1.5" iyy="273.3" iyz="1.0" izz="301.7"/>
    </inertial>
  </link>
  <joint name="left_mount_joint" type="fixed">
    <parent link="satellite"/>
    <child link="left_mount"/>
    <origin xyz="0 0.9 0.2" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="left_mount">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="left_joint1" type="revolute">
    <parent link="left_mount"/>
    <child link="left_link1"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="1.5"/>
  </joint>
  <link name="left_link1">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="left_joint2" type="revolute">
    <parent link="left_link1"/>
    <child link="left_link2"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="1.5"/>
  </joint>
  <link name="left_link2">
    <inertial>
      <origin xyz="0.02 0 0.22" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.09" ixy="0" ixz="0.002" iyy="0.09" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="left_joint3" type="revolute">
    <parent link="left_link2"/>
    <child link="left_link3"/>
    <origin xyz="0 0 0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="1.5"/>
  </joint>
  <link name="left_link3">
    <inertial>
      <origin xyz="0 0.01 0.18" rpy="0 0 0.3"/>
      <mass value="5.0"/>
      <inertia ixx="0.07" ixy="0" ixz="0" iyy="0.07" iyz="0.001" izz="0.008"/>
    </inertial>
  </link>
  <joint name="boom_joint" type="revolute">
    <parent link="left_link3"/>
    <child link="boom"/>
    <origin xyz="0.06 0 0.2" rpy="0 1.5707963267948966 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.9" upper="2.9" effort="10" velocity="1.5"/>
  </joint>
  <!-- sensor boom, branching from the middle of the left arm -->
  <link name="boom">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="boom_tip_joint" type="fixed">
    <parent link="boom"/>
    <child link="boom_tip"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
  </joint>
  <!-- camera at the boom tip (merged into the boom) -->
  <link name="boom_tip">
    <inertial>
      <origin xyz="0.01 0 0.02" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="left_joint4" type="continuous">
    <parent link="left_link3"/>
    <child link="left_link4"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="30" velocity="2.0"/>
  </joint>
  <link name="left_link4">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="left_joint5" type="revolute">
    <parent link="left_link4"/>
    <child link="left_link5"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="1.5"/>
  </joint>
  <link name="left_link5">
    <inertial>
      <origin xyz="0 0.01 0.05" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="left_joint6" type="continuous">
    <parent link="left_link5"/>
    <child link="left_link6"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="30" velocity="2.0"/>
  </joint>
  <link name="left_link6">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="left_tool_joint" type="fixed">
    <parent link="left_link6"/>
    <child link="left_tool"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
  </joint>
  <link name="left_tool"/>
  <joint name="right_mount_joint" type="fixed">
    <parent link="satellite"/>
    <child link="right_mount"/>
    <origin xyz="0 -0.9 0.2" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="right_mount">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="right_joint1" type="revolute">
    <parent link="right_mount"/>
    <child link="right_link1"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="1.5"/>
  </joint>
  <link name="right_link1">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="right_joint2" type="revolute">
    <parent link="right_link1"/>
    <child link="right_link2"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="1.5"/>
  </joint>
  <link name="right_link2">
    <inertial>
      <origin xyz="0 -0.02 0.2" rpy="0 0 0"/>
      <mass value="7.0"/>
      <inertia ixx="0.09" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.012"/>
    </inertial>
  </link>
  <joint name="right_joint3" type="prismatic">
    <parent link="right_link2"/>
    <child link="right_link3"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.3" effort="200" velocity="0.2"/>
  </joint>
  <link name="right_link3">
    <inertial>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="right_joint4" type="revolute">
    <parent link="right_link3"/>
    <child link="right_link4"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="1.5"/>
  </joint>
  <link name="right_link4">
    <inertial>
      <origin xyz="0 0.01 0.15" rpy="0.1 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="right_joint5" type="revolute">
    <parent link="right_link4"/>
    <child link="right_link5"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="1.5"/>
  </joint>
  <link name="right_link5">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="right_joint6" type="revolute">
    <parent link="right_link5"/>
    <child link="right_link6"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="1.5"/>
  </joint>
  <link name="right_link6">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="right_tool_joint" type="fixed">
    <parent link="right_link6"/>
    <child link="right_tool"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
  </joint>
  <link name="right_tool"/>
</robot>
