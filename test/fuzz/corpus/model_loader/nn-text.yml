%YAML:1.0
---
format: ir_terrain_model
version: 1
type: nn
name: tiny-nn-text
class_names:
   - grass
   - trees
   - road
features:
   hessian_threshold: 1.5000000130385160e-03
   octaves: 4
   layers_per_octave: 4
   initial_sampling_step: 1
   grid_selection: 1
   cell_size_px: 16
   max_features: 0
   subregions: 3
   descriptor_size: 36
training:
   dataset: ""
   split: ""
   frames: 0
   extracted: [ 0, 0, 0 ]
   kept: [ 0, 0, 0 ]
   seconds: 0.
   min_label_purity: 0.
   editing_k: 0
   editing_min_agreeing: 0
   held_out_split: ""
   held_out_accuracy: -1.
nn:
   k: 2
   sigma_factor: 1.5
   trees: 1
   checks: 8
   typical_distance: 0.5
   descriptors: !!opencv-matrix
      rows: 3
      cols: 36
      dt: f
      data: [ 0.000, 0.370, 0.740, 0.110, 0.480, 0.850, 0.220, 0.590, 0.960, 0.330, 0.700, 0.070, 0.440, 0.810, 0.180, 0.550, 0.920, 0.290, 0.660, 0.030, 0.400, 0.770, 0.140, 0.510, 0.880, 0.250, 0.620, 0.990, 0.360, 0.730, 0.100, 0.470, 0.840, 0.210, 0.580, 0.950, 0.320, 0.690, 0.060, 0.430, 0.800, 0.170, 0.540, 0.910, 0.280, 0.650, 0.020, 0.390, 0.760, 0.130, 0.500, 0.870, 0.240, 0.610, 0.980, 0.350, 0.720, 0.090, 0.460, 0.830, 0.200, 0.570, 0.940, 0.310, 0.680, 0.050, 0.420, 0.790, 0.160, 0.530, 0.900, 0.270, 0.640, 0.010, 0.380, 0.750, 0.120, 0.490, 0.860, 0.230, 0.600, 0.970, 0.340, 0.710, 0.080, 0.450, 0.820, 0.190, 0.560, 0.930, 0.300, 0.670, 0.040, 0.410, 0.780, 0.150, 0.520, 0.890, 0.260, 0.630, 0.000, 0.370, 0.740, 0.110, 0.480, 0.850, 0.220, 0.590 ]
   labels: !!opencv-matrix
      rows: 3
      cols: 1
      dt: i
      data: [ 1, 2, 3 ]
