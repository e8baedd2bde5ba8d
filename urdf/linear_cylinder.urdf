<?xml version="1.0"?>
<!--
  A linear electrohydraulic drive on a test stand (Rybarczyk, "Application of the MEMS Accelerometer as the
  Position Sensor in Linear Electrohydraulic Drive", Sects. 3 and 5):
  a cylinder of 250 mm stroke, piston ø40 / rod ø25 mm (its "A = 25 mm, aA = 40 mm"), horizontal, the rod along +x.
  The prismatic joint `rod` is the piston position from the fully retracted end (m).
  Moving mass 12 kg (piston, rod and a small carriage): plausible, not from the paper.
  The cylinder's anchors are the frames `rod_cyl_base` (on the stand) and `rod_cyl_rod` (on the
  rod end); at q = 0 their distance is the retracted pin-to-pin length 0.40 m.
-->
<robot name="linear_cylinder">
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
    <!-- 12 kg: a 0.10 x 0.10 x 0.08 m carriage, I = m/12 (a^2 + b^2). -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.0164" ixy="0" ixz="0" iyy="0.0164" iyz="0" izz="0.02"/>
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
</robot>
