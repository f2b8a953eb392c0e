<?xml version="1.0"?>
<!-- A wheeled base with a lift, a pan head and a three-joint arm, as mobile manipulators
     ship (spacerobot test model, SI units): a massless `base_footprint` root fixed to
     `base_link`; IMU and laser frames with zero-mass <inertial> blocks; continuous wheel
     and head joints; a prismatic lift; a tool point on a fixed joint. -->
<robot name="mobile_manipulator">
  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="-0.02 0.005 0.1" rpy="0 0 0"/>
      <mass value="45.0"/>
      <inertia ixx="1.2" ixy="0.01" ixz="-0.02" iyy="1.5" iyz="0.0" izz="2.1"/>
    </inertial>
  </link>
  <joint name="imu_joint" type="fixed">
    <parent link="base_link"/>
    <child link="imu_link"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0"/>
  </joint>
  <link name="imu_link">
    <inertial><mass value="0.0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="laser_joint" type="fixed">
    <parent link="base_link"/>
    <child link="laser"/>
    <origin xyz="0.25 0 0.15" rpy="3.141592653589793 0 0"/>
  </joint>
  <link name="laser">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.22 -0.02" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="left_wheel">
    <inertial>
      <mass value="1.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0075"/>
    </inertial>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.22 -0.02" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="right_wheel">
    <inertial>
      <mass value="1.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0075"/>
    </inertial>
  </link>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="-0.08 0 0.38" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.4" effort="450" velocity="0.1"/>
  </joint>
  <link name="torso_lift_link">
    <inertial>
      <origin xyz="-0.01 0 -0.05" rpy="0 0 0"/>
      <mass value="10.8"/>
      <inertia ixx="0.33" ixy="0.0" ixz="0.02" iyy="0.33" iyz="0.0" izz="0.09"/>
    </inertial>
  </link>
  <joint name="head_pan_joint" type="continuous">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="0.05 0 0.6" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="head_pan_link">
    <inertial>
      <origin xyz="0.03 0 0.05" rpy="0 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.013" ixy="0" ixz="0.001" iyy="0.012" iyz="0" izz="0.014"/>
    </inertial>
  </link>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_pan_link"/>
    <child link="head_camera_link"/>
    <origin xyz="0.1 0.02 0.1" rpy="0 0.2 0"/>
  </joint>
  <link name="head_camera_link"/>
  <joint name="shoulder_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0.12 0 0.35" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="33" velocity="1.25"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="upperarm_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upperarm_link"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
    <axis xyz="0.2 1 0.1"/>
    <limit lower="-1.2" upper="1.5" effort="131" velocity="1.45"/>
  </joint>
  <link name="upperarm_link">
    <inertial>
      <origin xyz="0.15 0.01 0" rpy="0 0 0.1"/>
      <mass value="2.3"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.016"/>
    </inertial>
  </link>
  <joint name="forearm_joint" type="revolute">
    <parent link="upperarm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" effort="76" velocity="1.57"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="forearm_link"/>
    <child link="tool_point"/>
    <origin xyz="0.28 0 0.01" rpy="0 0 0"/>
  </joint>
  <link name="tool_point"/>
</robot>
