# One U-SURF feature of a frame, as the terrain nodelet classified and tracked it.
float32 x               # position in the image, pixels (pixel centres at integer coordinates)
float32 y
float32 scale           # s = 1.2 L / 9, pixels (L: the Fast-Hessian filter size)
float32 response        # det(H) of the Fast-Hessian, intensities in [0, 1]
int8 laplacian_sign     # +1 dark blob, -1 bright blob
float32[] membership    # per class, in the order of TerrainFeatures.class_names, 0-1
int64 track_id          # the same id while the feature is tracked from frame to frame
int32 age               # frames the track was seen before this one
