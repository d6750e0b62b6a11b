<launch>
  <!-- Replays a bag of an IR drive through the terrain nodelet on simulated time, and shows it
       in rviz unless rviz:=false.
       bag:    the bag (e.g. demo_output/default_drive.bag from scripts/demo)
       rate:   playback rate
       start:  seconds into the bag to start at
       loop:   play the bag again and again (time jumps back at each start; tracking restarts)
       paused: start the bag paused (resume it with the service /player/pause_playback, data:
               false; the rostests do once everything is connected)
       image:  the bag's image topic (/ir/image_raw; its camera_info beside it)
       bag_tf: play the bag's /tf too (false: only the camera's topics and /tf_static, whose
               mounting the nodelet needs; a rover's recorded odom -> base_link would fight the
               nodelet's own). true shows the simulator's ground truth in rviz.
       camera: the namespace the outputs go under, <camera>/terrain (ir)
       model, params: as for ir_terrain.launch -->
  <arg name="bag"/>
  <arg name="rate" default="1.0"/>
  <arg name="start" default="0.0"/>
  <arg name="loop" default="false"/>
  <arg name="paused" default="false"/>
  <arg name="rviz" default="true"/>
  <arg name="image" default="/ir/image_raw"/>
  <arg name="bag_tf" default="false"/>
  <arg name="camera" default="ir"/>
  <arg name="model" default="$(find ir_terrain)/config/models/mlp-lm.yml"/>
  <arg name="params" default="$(find ir_terrain)/config/ir_terrain.yaml"/>

  <arg name="loop_flag" value="$(eval '--loop' if loop else '')"/>
  <arg name="pause_flag" value="$(eval '--pause' if paused else '')"/>
  <arg name="info_topic" value="$(eval arg('image').rsplit('/', 1)[0] + '/camera_info')"/>
  <arg name="topics_flag" value="$(eval '' if bag_tf else
      '--topics ' + ' '.join([arg('image'), arg('image') + '/compressed', arg('info_topic'), '/tf_static']))"/>

  <param name="use_sim_time" value="true"/>
  <!-- A replay wants every frame of the bag: a few frames of slack for a busy machine's jitter
       (a live camera wants the newest frame: queue_size 1, ir_terrain.launch's default). -->
  <include file="$(find ir_terrain)/launch/ir_terrain.launch">
    <arg name="queue_size" value="5"/>
    <arg name="image" value="$(arg image)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="model" value="$(arg model)"/>
    <arg name="params" value="$(arg params)"/>
  </include>
  <node pkg="rosbag" type="play" name="player" output="screen"
        args="--clock --delay 2 -r $(arg rate) -s $(arg start) $(arg loop_flag) $(arg pause_flag) $(arg bag) $(arg topics_flag)"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find ir_terrain)/config/ir_terrain.rviz"/>
</launch>
