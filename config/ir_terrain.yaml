# Parameters of ir_terrain/TerrainNodelet (loaded by the launch files into the nodelet's
# private namespace). `model` is set by the launch files' `model` argument.

# Segmentation (see include/ir_terrain/segmentation/membership_segmenter.h)
radius_px: 40.0     # r: features farther than this from a pixel do not count
sigma_px: 20.0      # standard deviation of the distance weighting
threshold: 0.1      # t: smallest winning membership that gives a label (else 0, unknown)
grid_factor: 8      # splatting grid step in pixels

# Gain control of 16-bit (thermal) images; 8-bit images pass through
gain_mode: adaptive          # adaptive | fixed (frozen after gain_freeze_after_frames) | manual
gain_low_percentile: 1.0
gain_high_percentile: 99.0
gain_adaptation: 0.1         # share of the way to the measured stretch per frame
gain_freeze_after_frames: 30
gain_manual_low: 0           # manual mode: counts mapped to 0 and 255
gain_manual_high: 65535

# Input (start-up only)
image_transport: raw          # raw (sensor_msgs/Image) | compressed (<image>/compressed, PNG/JPEG)
max_stamp_regression: 1.0     # s: a frame stamped up to this much before the last is stale
                              # (dropped); further back, time jumped (bag loop): tracking restarts
hold_frozen_frames: true      # identical consecutive frames (flat-field correction) repeat the
max_frozen_s: 5.0             # last result for up to this long; longer: a stuck camera
crop_top: 0                   # rows left out at the top and the bottom of every frame, e.g. a
crop_bottom: 0                # Boson's 640x514 raw frames: 2 telemetry rows; camera_info is of
                              # the whole frame and is cropped to match
rectified: false              # false: image_raw, camera_info's K and D (the tracker undistorts
                              # its keypoints); true: a rectified image (image_proc's image_rect),
                              # intrinsics from P, no distortion

# Outputs and input queue
overlay_alpha: 0.45  # opacity of the class colours on labels_color
queue_size: 1  # frames waiting for the nodelet: 1 processes the newest (least latency); a
               # bag replayed faster than the nodelet keeps up then loses frames (counted)
always_subscribe: false  # true: stay subscribed to the camera even when nobody listens
# expected_rate: 30.0     # Hz, for the diagnostics (input rate, processing budget, stamp gaps);
                          # unset (the default): measured from the stamps (median interval)

# Tracking and the camera pose (see README, "Tracking and the camera pose")
use_tracking: true
transfer_memberships: true    # a matched feature takes over its predecessor's membership
transfer_blend: 1.0           # share of the predecessor's membership when also classified
skip_classifier: true         # tracked features are not classified again
search_radius_px: 24.0
max_descriptor_distance: 0.35
estimator: usac_magsac        # ransac | usac_magsac | usac_default
ransac_threshold_px: 1.0
camera_height_m: 1.6          # scale of the monocular translation
reacquire_radius_px: 120.0    # search radius for the first frame after a freeze
odom_frame: odom
base_frame: base_link         # the rover's frame: tf and odometry give odom -> base_frame, the
                              # camera's mounting base_frame -> camera frame is looked up on tf
                              # (URDF); "": odom -> camera frame (a camera without a rover)
camera_frame: ""              # empty: the image's frame_id
publish_tf: true
tf_pose: predicted            # predicted (for the image time) | estimated
