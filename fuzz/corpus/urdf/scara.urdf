<?xml version="1.0"?>
<!-- The 2-DOF SCARA of Na et al., "Unknown System Dynamics Estimator for Motion Control of
     Nonlinear Robotic Systems", IEEE TIE, Table I and eq. (26): l1 = l2 = 0.25 m, m1 = 3.9 kg
     (link 1), m2 = 5 kg (joint 2), m3 = 2.7 kg (link 2), m4 = 1.5 kg (actuator).
     Eq. (26) models point masses: m1 at l1/2 and m2 at l1 (here link_1), m3 at l2/2 and m4 at l2
     (link_2). Each link's inertial is that pair lumped: its mass, centre of mass, and izz about the
     centre of mass; ixx and iyy (about in-plane axes, which never rotate in this planar arm) are
     given a small positive value so that the inertia is positive definite. They do not enter the
     dynamics, which equal (26) exactly (tested to 1e-12). Both joints turn about vertical z axes,
     so gravity (-z) gives G = 0, as in the paper. -->
<robot name="paper-scara">
  <link name="base"/>
  <joint name="joint_1" type="continuous">
    <parent link="base"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0.1952247191011236 0 0" rpy="0 0 0"/>
      <mass value="8.9"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.03523455056179775" iyz="0" izz="0.03423455056179775"/>
    </inertial>
  </link>
  <joint name="joint_2" type="continuous">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.16964285714285715 0 0" rpy="0 0 0"/>
      <mass value="4.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.016066964285714285" iyz="0" izz="0.015066964285714286"/>
    </inertial>
  </link>
  <!-- A tool frame without inertial, on a fixed joint: merged into link_2 (and ignored). -->
  <joint name="tool_joint" type="fixed">
    <parent link="link_2"/>
    <child link="tool"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
