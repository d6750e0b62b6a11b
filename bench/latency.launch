<launch>
  <!-- End-to-end latency of the terrain nodelet (doc/benchmarks.md):
       roslaunch ir_terrain latency.launch dataset:=$PWD/demo_output/default_drive -->
  <arg name="dataset"/>
  <arg name="rate" default="30"/>
  <arg name="frames" default="600"/>
  <node pkg="nodelet" type="nodelet" name="latency_manager" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="terrain" args="load ir_terrain/TerrainNodelet latency_manager"
        output="screen">
    <remap from="image" to="/ir/image_raw"/>
    <param name="model" value="$(find ir_terrain)/config/models/mlp-lm.yml"/>
    <param name="queue_size" value="1"/>
    <param name="base_frame" value=""/>  <!-- the probe sends images only: no rover on tf -->
  </node>
  <node pkg="ir_terrain" type="ir_terrain_latency_probe" name="probe" output="screen"
        required="true">
    <param name="dataset" value="$(arg dataset)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="frames" value="$(arg frames)"/>
  </node>
</launch>
