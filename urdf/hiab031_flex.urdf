<?xml version="1.0"?>
<!--
  hiab031_flex: the HIAB 031 of hiab031.urdf with each link's first bending mode lumped into a
  compliant hinge (issue 15 item 6). Everything below is as in hiab031.urdf except:
  - link 1 is split at its lift-cylinder pin (1.13 m): `link1` (0..1.13 m, 113 kg) and
    `link1_outer` (1.13..1.60 m, 47 kg), joined by the compliant joint `lift_boom_flex`;
  - link 2 is split at its tilt-cylinder pin (1.06 m): `link2` (0..1.06 m) and `link2_outer`
    (1.06..1.65 m, with the payload), joined by `jib_flex`. Link 2's masses (102.67 / 37.33 kg)
    keep its centre of mass at 0.75 m, and the inner part's ixx/izz carry what two uniform boxes
    miss of the whole link's inertia, so that undeflected the machine is hiab031.urdf exactly.
  - the hinges sit where the overhangs begin, so the bending the cylinders do not carry (the
    boom beyond its lift-cylinder pin, the jib beyond its tilt-cylinder pin) is the hinge's.
    The chips beyond a hinge ride on the outer part (scenes/hiab_path_sfc_mems_flex.toml).
  - stiffness and damping here give clamped modes of about 15 Hz (lift boom) and 20 Hz (jib)
    with ζ = 0.02 at the paper's start pose; a scene's [compliance.<joint>] sets them by
    frequency and damping ratio instead. These are plausible values for a heavy boom's first
    bending modes (10-30 Hz, ζ ≈ 0.02), chosen, not measured on the HIAB 031.
-->
<!--
  HIAB 031 two-link hydraulic boom, as in Honkakorpi, Vihonen, Mattila, "MEMS-based State Feedback
  Control of Multi-Body Hydraulic Manipulator" (Honkakorpi, Vihonen & Mattila, Fig. 3 and Sect. III).

  Frames (paper, Sect. II.A and Fig. 1): world Z up; each joint origin at the joint centre; each link
  lies along its own +y axis; joints rotate about +x. Angle 0 = link 1 horizontal and link 2 in line
  with link 1, so the joint angles are the paper's phi1 (lift) and phi2 (tilt). A positive angle
  raises the link (+y towards +z). The knuckle configuration has phi2 < 0 (jib below the lift boom).

  Figures and their sources:
  - l1 = 1.6 m, l2 = 1.65 m, payload 475 kg: paper Fig. 3.
  - link masses 160 / 140 kg (the cylinders' masses lumped in): this project's feasibility study of the boom (set A), inside the
    25–55 kg boom-part masses plus cylinders of the public HIAB XS 031 model (Petrović & Mattila 2022, HydraulicManipulatorVDC).
  - inertias: solid boxes of the visual size with those masses, I = m/12 (a^2 + b^2).
  - payload inertia: a 475 kg steel cube, side (475/7850)^(1/3) = 0.392 m, I = m s^2 / 6.
  - column 307 kg: Petrović & Mattila 2022 (the base is fixed; its mass does not enter the dynamics).
  - lift-joint height 1.2 m above the column foot: a plausible column height, not from the paper.
  - cylinder anchors: the feasibility study's set A (derived there from a feasibility model that meets
    Table I; treated as a start, calibrated in the `identify` command).
      lift: base pin 0.456 m out, 0.290 m below joint 1; rod pin 1.13 m along link 1.
      tilt: base pin 0.328 m behind, 0.038 m below joint 2 on link 1; rod pin 1.06 m along link 2.
  - joint limits: the angles at which each 545 mm stroke cylinder (paper Sect. III) is fully
    retracted or extended, with retracted pin-to-pin lengths 1.000 m (lift) and 0.800 m (tilt):
      lift: L(0.5198) = 1.000 m, L(1.7384) = 1.545 m;  tilt: L(-2.4650) = 0.800 m, L(-0.4881) = 1.345 m.
    boomlab derives each cylinder's retracted length and stroke from these limits and checks the
    stroke against the scene's 545 mm.
-->
<robot name="hiab031_flex" xmlns:boomlab="https://github.com/boomlab/urdf">
  <material name="column_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="hiab_red"><color rgba="0.75 0.10 0.10 1"/></material>
  <material name="payload_steel"><color rgba="0.55 0.57 0.60 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.6" rpy="0 0 0"/>
      <mass value="307"/>
      <inertia ixx="39.1" ixy="0" ixz="0" iyy="39.1" iyz="0" izz="4.6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.6" rpy="0 0 0"/>
      <geometry><box size="0.30 0.30 1.20"/></geometry>
      <material name="column_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0.30 0.91" rpy="0 0 0"/>
      <geometry><box size="0.12 0.32 0.10"/></geometry>
      <material name="column_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.6" rpy="0 0 0"/>
      <geometry><box size="0.30 0.30 1.20"/></geometry>
    </collision>
  </link>

  <!-- Joint 1 (lift): at the column top. -->
  <joint name="lift" type="revolute">
    <origin xyz="0 0 1.2" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link1"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.5198" upper="1.7384" effort="60000" velocity="1.5"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0.565 0" rpy="0 0 0"/>
      <mass value="113"/>
      <inertia ixx="12.613" ixy="0" ixz="0" iyy="0.9652" iyz="0" izz="12.401"/>
    </inertial>
    <visual>
      <origin xyz="0 0.565 0" rpy="0 0 0"/>
      <geometry><box size="0.20 1.13 0.25"/></geometry>
      <material name="hiab_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.09" length="0.24"/></geometry>
      <material name="hiab_red"/>
    </visual>
    <collision>
      <origin xyz="0 0.565 0" rpy="0 0 0"/>
      <geometry><box size="0.20 1.13 0.25"/></geometry>
    </collision>
  </link>

  <!-- Link 1's bending, lumped at its lift-cylinder pin. -->
  <joint name="lift_boom_flex" type="revolute">
    <origin xyz="0 1.13 0" rpy="0 0 0"/>
    <parent link="link1"/>
    <child link="link1_outer"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.2" effort="60000" velocity="1.5"/>
    <boomlab:compliance stiffness="1.1175e7" damping="4743"/>
  </joint>

  <link name="link1_outer">
    <inertial>
      <origin xyz="0 0.235 0" rpy="0 0 0"/>
      <mass value="47"/>
      <inertia ixx="1.1100" ixy="0" ixz="0" iyy="0.4015" iyz="0" izz="1.0219"/>
    </inertial>
    <visual>
      <origin xyz="0 0.235 0" rpy="0 0 0"/>
      <geometry><box size="0.20 0.47 0.25"/></geometry>
      <material name="hiab_red"/>
    </visual>
    <collision>
      <origin xyz="0 0.235 0" rpy="0 0 0"/>
      <geometry><box size="0.20 0.47 0.25"/></geometry>
    </collision>
  </link>

  <!-- Joint 2 (tilt): at the end of link 1. -->
  <joint name="tilt" type="revolute">
    <origin xyz="0 0.47 0" rpy="0 0 0"/>
    <parent link="link1_outer"/>
    <child link="link2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.4650" upper="-0.4881" effort="40000" velocity="1.5"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0 0.53 0" rpy="0 0 0"/>
      <mass value="102.67"/>
      <inertia ixx="12.385" ixy="0" ixz="0" iyy="0.5613" iyz="0" izz="12.260"/>
    </inertial>
    <visual>
      <origin xyz="0 0.53 0" rpy="0 0 0"/>
      <geometry><box size="0.16 1.06 0.20"/></geometry>
      <material name="hiab_red"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.08" length="0.22"/></geometry>
      <material name="hiab_red"/>
    </visual>
    <collision>
      <origin xyz="0 0.53 0" rpy="0 0 0"/>
      <geometry><box size="0.16 1.06 0.20"/></geometry>
    </collision>
  </link>

  <!-- Link 2's bending, lumped at its tilt-cylinder pin. -->
  <joint name="jib_flex" type="revolute">
    <origin xyz="0 1.06 0" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="link2_outer"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.2" effort="40000" velocity="1.5"/>
    <boomlab:compliance stiffness="2.8736e6" damping="914.7"/>
  </joint>

  <link name="link2_outer">
    <inertial>
      <origin xyz="0 0.295 0" rpy="0 0 0"/>
      <mass value="37.33"/>
      <inertia ixx="1.2074" ixy="0" ixz="0" iyy="0.2041" iyz="0" izz="1.1625"/>
    </inertial>
    <visual>
      <origin xyz="0 0.295 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.59 0.20"/></geometry>
      <material name="hiab_red"/>
    </visual>
    <collision>
      <origin xyz="0 0.295 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.59 0.20"/></geometry>
    </collision>
  </link>

  <!-- The 475 kg payload, rigidly at the tip (paper Fig. 3); the tip point P(x, y) is this frame. -->
  <joint name="payload_mount" type="fixed">
    <origin xyz="0 0.59 0" rpy="0 0 0"/>
    <parent link="link2_outer"/>
    <child link="payload"/>
  </joint>

  <link name="payload">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="475"/>
      <inertia ixx="12.17" ixy="0" ixz="0" iyy="12.17" iyz="0" izz="12.17"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.392 0.392 0.392"/></geometry>
      <material name="payload_steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.392 0.392 0.392"/></geometry>
    </collision>
  </link>

  <!-- Cylinder anchor frames: massless links on fixed joints (the pins). -->
  <joint name="lift_cyl_base_mount" type="fixed">
    <origin xyz="0 0.456 0.910" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="lift_cyl_base"/>
  </joint>
  <link name="lift_cyl_base"/>

  <joint name="lift_cyl_rod_mount" type="fixed">
    <origin xyz="0 1.13 0" rpy="0 0 0"/>
    <parent link="link1"/>
    <child link="lift_cyl_rod"/>
  </joint>
  <link name="lift_cyl_rod"/>

  <joint name="tilt_cyl_base_mount" type="fixed">
    <origin xyz="0 0.142 -0.038" rpy="0 0 0"/>
    <parent link="link1_outer"/>
    <child link="tilt_cyl_base"/>
  </joint>
  <link name="tilt_cyl_base"/>

  <joint name="tilt_cyl_rod_mount" type="fixed">
    <origin xyz="0 1.06 0" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="tilt_cyl_rod"/>
  </joint>
  <link name="tilt_cyl_rod"/>
</robot>
