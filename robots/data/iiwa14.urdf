<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820, 7 DoF, written for lazymapf from the published kinematics:
    base -> A2 axis 0.360 m (0.1575 + 0.2025), A2 -> A4 0.420 m (0.2045 + 0.2155),
    A4 -> A6 0.400 m (0.1845 + 0.2155), A6 -> flange 0.126 m (0.081 + 0.045);
    flange at 1.306 m above the base with all joints at zero (arm straight up).
  Joint limits A1..A7: +-170, +-120, +-170, +-120, +-170, +-120, +-175 deg;
  velocity limits 85, 85, 100, 75, 130, 135, 135 deg/s; torques 320, 320, 176,
  176, 110, 40, 40 Nm. All link frames are parallel to the base frame at q = 0.

  Geometry is primitives only, no meshes. URDF has no capsule element (and
  Pinocchio's URDF parser drops one), so each arm link carries a capsule built
  from a cylinder with a sphere of the same radius at each end. The capsules run
  joint to joint along the link's z axis; radii link_1..link_7 are 0.080, 0.080,
  0.075, 0.075, 0.070, 0.065, 0.060 m, meant as the housing radius plus about
  1 cm (estimated from the arm's published size, not fitted to CAD meshes). The
  base is a plain cylinder, r 0.11 m, z 0..0.155 m (it sits on its mounting
  surface, nothing below z = 0); iiwa_link_ee is a flange stub, r 0.045 m,
  0.015 m above the flange plane. Masses are rough, inertias solid-cylinder
  estimates. Visual geometry is the same primitives.
-->
<robot name="iiwa14">
  <material name="kuka_orange">
    <color rgba="1.0 0.4 0.0 1.0"/>
  </material>
  <material name="kuka_grey">
    <color rgba="0.55 0.55 0.55 1.0"/>
  </material>
  <material name="flange_grey">
    <color rgba="0.3 0.3 0.3 1.0"/>
  </material>

  <link name="link_0">
    <inertial>
      <origin xyz="0 0 0.0775" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.025135" ixy="0" ixz="0" iyy="0.025135" iyz="0" izz="0.030250"/>
    </inertial>
    <visual name="visual_cylinder">
      <origin xyz="0 0 0.0775" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.11" length="0.155"/>
      </geometry>
      <material name="kuka_grey"/>
    </visual>
    <collision name="collision_cylinder">
      <origin xyz="0 0 0.0775" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.11" length="0.155"/>
      </geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_1" type="revolute">
    <parent link="link_0"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="320" velocity="1.483530"/>
  </joint>

  <link name="link_1">
    <inertial>
      <origin xyz="0 0 0.10125" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.020069" ixy="0" ixz="0" iyy="0.020069" iyz="0" izz="0.012800"/>
    </inertial>
    <visual name="visual_cylinder">
      <origin xyz="0 0 0.10125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.2025"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_high">
      <origin xyz="0 0 0.2025" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="collision_cylinder">
      <origin xyz="0 0 0.10125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.2025"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_high">
      <origin xyz="0 0 0.2025" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.2025" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="320" velocity="1.483530"/>
  </joint>

  <link name="link_2">
    <inertial>
      <origin xyz="0 0 0.10225" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.020340" ixy="0" ixz="0" iyy="0.020340" iyz="0" izz="0.012800"/>
    </inertial>
    <visual name="visual_cylinder">
      <origin xyz="0 0 0.10225" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.2045"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_high">
      <origin xyz="0 0 0.2045" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="collision_cylinder">
      <origin xyz="0 0 0.10225" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.2045"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_high">
      <origin xyz="0 0 0.2045" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.2045" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.745329"/>
  </joint>

  <link name="link_3">
    <inertial>
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.015829" ixy="0" ixz="0" iyy="0.015829" iyz="0" izz="0.008437"/>
    </inertial>
    <visual name="visual_cylinder">
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.2155"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_high">
      <origin xyz="0 0 0.2155" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="collision_cylinder">
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.2155"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_high">
      <origin xyz="0 0 0.2155" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.2155" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.308997"/>
  </joint>

  <link name="link_4">
    <inertial>
      <origin xyz="0 0 0.09225" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.011456" ixy="0" ixz="0" iyy="0.011456" iyz="0" izz="0.007594"/>
    </inertial>
    <visual name="visual_cylinder">
      <origin xyz="0 0 0.09225" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.1845"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_high">
      <origin xyz="0 0 0.1845" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="collision_cylinder">
      <origin xyz="0 0 0.09225" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.1845"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_high">
      <origin xyz="0 0 0.1845" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.075"/>
      </geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0.1845" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="110" velocity="2.268928"/>
  </joint>

  <link name="link_5">
    <inertial>
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.008662" ixy="0" ixz="0" iyy="0.008662" iyz="0" izz="0.004165"/>
    </inertial>
    <visual name="visual_cylinder">
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.07" length="0.2155"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.07"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_high">
      <origin xyz="0 0 0.2155" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.07"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="collision_cylinder">
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.07" length="0.2155"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.07"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_high">
      <origin xyz="0 0 0.2155" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.07"/>
      </geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0.2155" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="40" velocity="2.356194"/>
  </joint>

  <link name="link_6">
    <inertial>
      <origin xyz="0 0 0.0405" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.002885" ixy="0" ixz="0" iyy="0.002885" iyz="0" izz="0.003803"/>
    </inertial>
    <visual name="visual_cylinder">
      <origin xyz="0 0 0.0405" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.065" length="0.081"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.065"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_high">
      <origin xyz="0 0 0.081" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.065"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="collision_cylinder">
      <origin xyz="0 0 0.0405" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.065" length="0.081"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.065"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_high">
      <origin xyz="0 0 0.081" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.065"/>
      </geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0 0.081" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="40" velocity="2.356194"/>
  </joint>

  <link name="link_7">
    <inertial>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000321" ixy="0" ixz="0" iyy="0.000321" iyz="0" izz="0.000540"/>
    </inertial>
    <visual name="visual_cylinder">
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.045"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.06"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual name="visual_sphere_high">
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.06"/>
      </geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision name="collision_cylinder">
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.045"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_low">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.06"/>
      </geometry>
    </collision>
    <collision name="collision_sphere_high">
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.06"/>
      </geometry>
    </collision>
  </link>

  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>

  <link name="iiwa_link_ee">
    <inertial>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000026" ixy="0" ixz="0" iyy="0.000026" iyz="0" izz="0.000051"/>
    </inertial>
    <visual name="visual_cylinder">
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.015"/>
      </geometry>
      <material name="flange_grey"/>
    </visual>
    <collision name="collision_cylinder">
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.015"/>
      </geometry>
    </collision>
  </link>
</robot>
