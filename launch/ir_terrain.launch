<launch>
  <!-- ir_terrain on a rover: the terrain nodelet on an IR camera.
       image:    the camera's image topic (its camera_info is found beside it)
       manager:  a nodelet manager to join (e.g. the camera driver's), or leave empty to start
                 one named ir_terrain_manager
       model:    a model file (config/models/*.yml[.gz])
       base_frame, odom_frame, publish_tf, image_transport: the nodelet's parameters of those
                 names (README, "The nodelet"), set over the params file -->
  <arg name="camera" default="ir"/>
  <arg name="image" default="/$(arg camera)/image_raw"/>
  <arg name="manager" default=""/>
  <arg name="model" default="$(find ir_terrain)/config/models/mlp-lm.yml"/>
  <arg name="params" default="$(find ir_terrain)/config/ir_terrain.yaml"/>
  <arg name="base_frame" default=""/>
  <arg name="odom_frame" default="odom"/>
  <arg name="publish_tf" default="true"/>
  <arg name="image_transport" default="raw"/>

  <arg name="start_manager" value="$(eval manager == '')"/>
  <arg name="manager_name" value="$(eval 'ir_terrain_manager' if manager == '' else manager)"/>
  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="ir_terrain_manager"
        args="manager" output="screen"/>

  <node pkg="nodelet" type="nodelet" name="ir_terrain"
        args="load ir_terrain/TerrainNodelet $(arg manager_name)" output="screen">
    <remap from="image" to="$(arg image)"/>
    <rosparam command="load" file="$(arg params)"/>
    <param name="model" value="$(arg model)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="image_transport" value="$(arg image_transport)"/>
  </node>
</launch>
