<?xml version="1.0"?>
<!--
  A linear electrohydraulic drive on a test stand (Rybarczyk, "Application of the MEMS Accelerometer as the
  Position Sensor in Linear Electrohydraulic Drive", Sects. 3 and 5):
  a cylinder of 250 mm stroke, piston ø40 / rod ø25 mm (its "A = 25 mm, aA = 40 mm"), horizontal, the rod along +x.
  The prismatic joint `rod` is the piston position from the fully retracted end (m).
  Moving mass 15 kg: piston and ø25 rod (≈2 kg), a carriage on linear guides (≈12 kg) and the
  BNO055 housing and its bracket (≈1 kg): plausible, the paper gives no mass.
  The accelerometer frame `rod_accel` sits on the carriage, x along the motion (paper Sect. 5).
  The cylinder's anchors are the frames `rod_cyl_base` (on the stand) and `rod_cyl_rod` (on the
  rod end); at q = 0 their distance is the retracted pin-to-pin length 0.40 m.
-->
<robot name="linear_drive">
  <link name="stand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="1.0" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="1.0"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.8 0.12 0.04"/></geometry>
    </visual>
  </link>
  <joint name="rod" type="prismatic">
    <origin xyz="0.40 0 0" rpy="0 0 0"/>
    <parent link="stand"/>
    <child link="rod_end"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.25" effort="30000" velocity="1.0"/>
  </joint>
  <link name="rod_end">
    <!-- 15 kg: a 0.10 x 0.10 x 0.08 m carriage, I = m/12 (a^2 + b^2). -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="0.0205" ixy="0" ixz="0" iyy="0.0205" iyz="0" izz="0.025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.10 0.10 0.08"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.10 0.10 0.08"/></geometry>
    </collision>
  </link>
  <joint name="rod_cyl_base_mount" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="stand"/>
    <child link="rod_cyl_base"/>
  </joint>
  <link name="rod_cyl_base"/>
  <joint name="rod_cyl_rod_mount" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="rod_end"/>
    <child link="rod_cyl_rod"/>
  </joint>
  <link name="rod_cyl_rod"/>
  <joint name="rod_accel_mount" type="fixed">
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <parent link="rod_end"/>
    <child link="rod_accel"/>
  </joint>
  <link name="rod_accel">
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.04 0.03 0.02"/></geometry>
    </visual>
  </link>
</robot>
