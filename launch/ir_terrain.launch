<launch>
  <!-- ir_terrain on a rover: the terrain nodelet on an IR camera, its outputs under the camera's
       namespace (/ir/terrain/labels, /ir/terrain/odometry, ...).
       camera:    the camera's namespace (ir)
       image:     the camera's image topic (its camera_info is found beside it)
       namespace: where the outputs go (default <camera>/terrain)
       manager:   a nodelet manager to join (e.g. the camera driver's, by its full name), or
                  leave empty to start one, <namespace>/ir_terrain_manager
       respawn:   start the nodelet (and the manager started here) again when it dies (true, for
                  a rover)
       model:    a model file (config/models/*.yml[.gz])
       base_frame, odom_frame, publish_tf, image_transport, queue_size: the nodelet's
                 parameters of those names (README, "The nodelet"), set over the params file;
                 base_frame:="" for a camera without a rover (odom -> the camera frame)
       launch_prefix: put before the manager started here, e.g. "valgrind" or "xterm -e gdb
                 -ex run -args" (default: the environment's IR_TERRAIN_MANAGER_PREFIX, which the
                 sanitizer tests set to preload AddressSanitizer) -->
  <arg name="camera" default="ir"/>
  <arg name="image" default="/$(arg camera)/image_raw"/>
  <arg name="namespace" default="$(arg camera)/terrain"/>
  <arg name="respawn" default="true"/>
  <arg name="manager" default=""/>
  <arg name="model" default="$(find ir_terrain)/config/models/mlp-lm.yml"/>
  <arg name="params" default="$(find ir_terrain)/config/ir_terrain.yaml"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="odom_frame" default="odom"/>
  <arg name="publish_tf" default="true"/>
  <arg name="image_transport" default="raw"/>
  <arg name="queue_size" default="1"/>
  <arg name="launch_prefix" default="$(optenv IR_TERRAIN_MANAGER_PREFIX)"/>

  <arg name="start_manager" value="$(eval manager == '')"/>
  <arg name="manager_name" value="$(eval 'ir_terrain_manager' if manager == '' else manager)"/>
  <group ns="$(arg namespace)">
  <!-- Respawned after 1 s, the loader after 2 s: the new manager is up when the loader comes
       back to load the nodelet into it (manager_restart.test). -->
  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="ir_terrain_manager"
        args="manager" output="screen" respawn="$(arg respawn)" respawn_delay="1"
        launch-prefix="$(arg launch_prefix)"/>

  <node pkg="nodelet" type="nodelet" name="ir_terrain"
        args="load ir_terrain/TerrainNodelet $(arg manager_name)" output="screen"
        respawn="$(arg respawn)" respawn_delay="2">
    <remap from="image" to="$(arg image)"/>
    <rosparam command="load" file="$(arg params)"/>
    <param name="model" value="$(arg model)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="image_transport" value="$(arg image_transport)"/>
    <param name="queue_size" value="$(arg queue_size)"/>
  </node>
  </group>
</launch>
