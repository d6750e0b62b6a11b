<launch>
  <!-- ir_terrain on a rover: the terrain nodelet on an IR camera.
       image:    the camera's image topic (its camera_info is found beside it)
       manager:  a nodelet manager to join (e.g. the camera driver's), or leave empty to start
                 one named ir_terrain_manager
       model:    a model file (config/models/*.yml[.gz]) -->
  <arg name="camera" default="ir"/>
  <arg name="image" default="/$(arg camera)/image_raw"/>
  <arg name="manager" default=""/>
  <arg name="model" default="$(find ir_terrain)/config/models/mlp-lm.yml"/>
  <arg name="params" default="$(find ir_terrain)/config/ir_terrain.yaml"/>

  <arg name="start_manager" value="$(eval manager == '')"/>
  <arg name="manager_name" value="$(eval 'ir_terrain_manager' if manager == '' else manager)"/>
  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="ir_terrain_manager"
        args="manager" output="screen"/>

  <node pkg="nodelet" type="nodelet" name="ir_terrain"
        args="load ir_terrain/TerrainNodelet $(arg manager_name)" output="screen">
    <remap from="image" to="$(arg image)"/>
    <rosparam command="load" file="$(arg params)"/>
    <param name="model" value="$(arg model)"/>
  </node>
</launch>
