# The classified features of one frame (topic `features`); the header is the image's.
std_msgs/Header header
string[] class_names    # the model's classes (label values 1..N in this order; the method's:
                        # grass, trees, road): the order of each feature's membership
TerrainFeature[] features
