# An example for robot_localization's ekf_localization_node: ir_terrain's odometry fused with the
# rover's IMU, the EKF publishing odom -> base_link. Run ir_terrain with publish_tf: false (the
# EKF owns that transform) and base_frame: base_link:
#
#   roslaunch ir_terrain ir_terrain.launch camera:=ir base_frame:=base_link publish_tf:=false
#   rosrun robot_localization ekf_localization_node __name:=ekf \
#     _yaml:=... (or <rosparam command="load" file="$(find ir_terrain)/config/robot_localization_ekf.yaml"/>
#     in the EKF's <node>)
#
# Not run by the tests: Debian packages no robot_localization. The frames and the message
# follow REP-105 and nav_msgs/Odometry as ir_terrain publishes them (README, "On a rover").
frequency: 30
sensor_timeout: 0.2          # a 9 Hz camera's frames are 0.11 s apart
two_d_mode: false            # off-road: pitch and roll matter
publish_tf: true
map_frame: map
odom_frame: odom             # ir_terrain's odom_frame
base_link_frame: base_link   # ir_terrain's base_frame: odometry's child_frame_id
world_frame: odom

# ir_terrain's odometry: the twist, in base_link, with its covariance. Both its twist and its
# pose covariance are calibrated against the truth of simulated drives (doc/benchmarks.md,
# "Covariance honesty"); the pose is dead reckoning whose covariance grows with the drift. Fuse
# the twist (below), or the pose too (x..yaw true) where ir_terrain is the only source of
# position, with odom0_differential: true beside another odometry.
odom0: /ir/terrain/odometry
odom0_config: [false, false, false,   # x, y, z
               false, false, false,   # roll, pitch, yaw
               true,  true,  true,    # vx, vy, vz
               true,  true,  true,    # vroll, vpitch, vyaw
               false, false, false]   # ax, ay, az
odom0_differential: false
odom0_relative: false
odom0_queue_size: 5

# The rover's IMU: roll and pitch from gravity, and the angular rates.
imu0: /imu/data
imu0_config: [false, false, false,
              true,  true,  false,
              false, false, false,
              true,  true,  true,
              false, false, false]
imu0_differential: false
imu0_remove_gravitational_acceleration: true
imu0_queue_size: 10
