<?xml version="1.0"?>
<!-- A rover for the frames test (rover_frames.test): the IR camera on a mast 1.6 m above
     base_link and 0.5 m ahead of it, pitched 7 deg down (the simulated drive's tilt, so the
     simulator's ground truth implies a level base) and yawed 15 deg to the left. -->
<robot name="ir_terrain_test_rover">
  <link name="base_link"/>
  <link name="ir_link"/>
  <link name="ir_optical"/>
  <joint name="ir_mount" type="fixed">
    <parent link="base_link"/>
    <child link="ir_link"/>
    <origin xyz="0.5 0 1.6" rpy="0 0.122173 0.261799"/>
  </joint>
  <!-- REP-103 optical frame: z forward, x right, y down. -->
  <joint name="ir_optical_joint" type="fixed">
    <parent link="ir_link"/>
    <child link="ir_optical"/>
    <origin xyz="0 0 0" rpy="-1.570796 0 -1.570796"/>
  </joint>
</robot>
