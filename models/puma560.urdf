<?xml version="1.0"?>
<!-- The Unimation Puma 560 with the classic published parameters: standard Denavit-Hartenberg
     kinematics and link inertial parameters of Armstrong, Khatib and Burdick, "The explicit
     dynamic model and inertial parameters of the PUMA 560 arm", IEEE ICRA 1986, as tabulated in
     P. Corke's Robotics Toolbox (mdl_puma560): d = [0, 0, 0.15005, 0.4318, 0, 0],
     a = [0, 0.4318, 0.0203, 0, 0, 0], alpha = [pi/2, 0, -pi/2, pi/2, -pi/2, 0];
     m = [-, 17.4, 4.8, 0.82, 0.34, 0.09] kg; centres of mass and principal inertias in the DH link
     frames as published. Motor rotor inertias and gear ratios are not part of URDF and are left out.
     How DH maps to URDF: URDF link "link_i" is DH frame i-1 turned by q_i about its z axis; the DH
     constant part Tz(d_i) Tx(a_i) Rx(alpha_i) becomes the origin of joint i+1 and of link i's
     inertial. Link 1's mass was not published (its centre of mass lies on the fixed axis 1, so
     its mass has no effect on the dynamics); we put 1 kg there, and give link 1 small inertias
     about its two other axes (it only ever turns about axis 1, so they have no effect either).
     Link 3's published principal inertias (0.066, 0.086, 0.0125 kg m^2) break the triangle
     inequality (0.066 + 0.0125 < 0.086: no mass distribution has them); they are kept as
     published, so `usde dynamics` and `usde run` warn about link_3 (and refuse it when strict).
     The base is z-up, gravity -z. -->
<robot name="puma560">
  <link name="base"/>
  <joint name="joint_1" type="revolute">
    <parent link="base"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0 0.0 0.0" rpy="1.5707963267948966 0 0"/>
      <mass value="1.0"/>
      <!-- Only the moment about the joint axis (0.35, the published I_zz) enters the dynamics of
           link 1, which turns about that axis alone; the two others are set to 0.18 so that the
           inertia is physically realizable (A + B >= C, as MuJoCo's compiler demands). -->
      <inertia ixx="0.18" ixy="0" ixz="0" iyy="0.35" iyz="0" izz="0.18"/>
    </inertial>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.068 0.006 0.2275" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0.0 0.07 0.16415" rpy="-1.5707963267948966 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.086" iyz="0" izz="0.0125"/>
    </inertial>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3"/>
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0 1.1634144591899855e-18 0.45080000000000003" rpy="1.5707963267948966 0 0"/>
      <mass value="0.82"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0.4318" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3"/>
  </joint>
  <link name="link_5">
    <inertial>
      <origin xyz="0 0.0 0.0" rpy="-1.5707963267948966 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="3"/>
  </joint>
  <link name="link_6">
    <inertial>
      <origin xyz="0 0.0 0.032" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="4e-05"/>
    </inertial>
  </link>
  <joint name="flange" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
