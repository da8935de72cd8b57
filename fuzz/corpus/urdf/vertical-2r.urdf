<?xml version="1.0"?>
<!-- A vertical two-link arm with gravity: both joints turn about horizontal y axes, so gravity
     (-z) loads them. Uniform aluminium-like links, 0.4 m and 0.3 m long, 2.0 kg and 1.2 kg, with a
     0.5 kg motor at joint 2 on link 1 (merged through a fixed joint). Rod inertia m L^2 / 12 about
     the centre, a thin 0.04 m square section otherwise. At q = 0 the arm points straight up.
     Our own model (no external source); it exists so that the USDE has gravity to estimate. -->
<robot name="vertical-2r">
  <link name="base">
    <inertial>
      <origin xyz="0 0 -0.05"/>
      <mass value="5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="50" velocity="5"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.026933" ixy="0" ixz="0" iyy="0.026933" iyz="0" izz="0.000533"/>
    </inertial>
  </link>
  <joint name="motor_mount" type="fixed">
    <parent link="upper_arm"/>
    <child link="elbow_motor"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
  </joint>
  <link name="elbow_motor">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="elbow_motor"/>
    <child link="forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="30" velocity="5"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00916" ixy="0" ixz="0" iyy="0.00916" iyz="0" izz="0.00032"/>
    </inertial>
  </link>
</robot>
