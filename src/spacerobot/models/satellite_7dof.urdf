<?xml version="1.0"?>
<!-- A 500 kg satellite with a 7-joint arm (spacerobot test and benchmark model).
     SI units. The arm is mounted on the +x face with its z-axis along +x; the mount
     flange is fixed (merged into the base) and the tool frame is massless. -->
<robot name="satellite_7dof">
  <!-- satellite bus: 500 kg, 2.0 x 1.8 x 1.6 m box, CoM slightly off the geometric centre -->
  <link name="satellite">
    <inertial>
      <origin xyz="0.02 -0.01 0.03" rpy="0 0 0"/>
      <mass value="500.0"/>
      <inertia ixx="241.7" ixy="2.5" ixz="-1.5" iyy="273.3" iyz="1.0" izz="301.7"/>
    </inertial>
  </link>
  <joint name="mount_joint" type="fixed">
    <parent link="satellite"/>
    <child link="arm_mount"/>
    <origin xyz="1.0 0.0 0.2" rpy="0 1.5707963267948966 0"/>
  </joint>
  <!-- mount flange, fixed to the bus -->
  <link name="arm_mount">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0133" ixy="0" ixz="0" iyy="0.0133" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="arm_mount"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="1.5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 -0.03 0.12" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.08" ixy="0.0" ixz="0.0" iyy="0.075" iyz="0.005" izz="0.025"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="1.5"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.04 0.18" rpy="0.1 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.1" iyz="0.0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="1.5"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.03 0.13" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.06" ixy="0.001" ixz="0.0" iyy="0.06" iyz="0.0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="1.5"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 -0.03 0.16" rpy="0 0.05 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.07" ixy="0.0" ixz="0.0" iyy="0.07" iyz="0.0" izz="0.012"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="20" velocity="1.5"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0.02 0.10" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.03" ixy="0.0" ixz="0.0" iyy="0.03" iyz="0.0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="20" velocity="1.5"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0.01 0.04" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.008" ixy="0.0" ixz="0.0" iyy="0.008" iyz="0.0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="10" velocity="1.5"/>
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.003" ixy="0.0" ixz="0.0" iyy="0.003" iyz="0.0" izz="0.002"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link7"/>
    <child link="tool"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
  <!-- tool centre point: a massless frame -->
  <link name="tool"/>
</robot>
