<launch>
  <!-- Replays the default drive (scripts/demo renders it) through the terrain nodelet, on the
       bag's clock (simulated time).
       bag:     the drive's bag (default: the one scripts/demo writes in the source tree; from
                the install space, give it: bag:=$PWD/demo_output/default_drive.bag)
       record:  if set, a bag to record the nodelet's outputs into
       model:   the model file -->
  <arg name="bag" default="$(find ir_terrain)/demo_output/default_drive.bag"/>
  <arg name="record" default=""/>
  <arg name="model" default="$(find ir_terrain)/config/models/mlp-lm.yml"/>
  <arg name="rate" default="1.0"/>

  <param name="use_sim_time" value="true"/>
  <include file="$(find ir_terrain)/launch/ir_terrain.launch">
    <arg name="image" value="/ir/image_raw"/>
    <arg name="model" value="$(arg model)"/>
  </include>
  <node pkg="rosbag" type="play" name="player" required="true"
        args="--clock --delay 3 -r $(arg rate) $(arg bag)"/>
  <node unless="$(eval record == '')" pkg="rosbag" type="record" name="recorder"
        args="-O $(arg record) /ir/terrain/labels /ir/terrain/labels_color /ir/terrain/confidence"/>
</launch>
