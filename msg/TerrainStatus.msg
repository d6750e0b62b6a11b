# What the terrain nodelet did with one frame (topic `status`); the header is the image's.
std_msgs/Header header
uint32 features         # detected
uint32 tracked          # matched to the previous frame
uint32 classified       # given to the classifier (the others kept a tracked membership)
uint32 inliers          # of the relative pose's fundamental matrix
string tracking_state   # off, initializing, tracking, coasting, lost, reset, frozen (a repeated image)
string failure          # why no relative pose was measured, empty if one was
float32 gain_ms         # per-stage wall-clock times, milliseconds
float32 features_ms
float32 match_ms
float32 classify_ms
float32 segment_ms
float32 pose_ms
float32 total_ms
