# The classified features of one frame (topic `features`); the header is the image's.
std_msgs/Header header
string[] class_names    # grass, trees, road: the order of each feature's membership
TerrainFeature[] features
