%YAML:1.0
---
format: ir_terrain_model
version: 1
type: nn
name: tiny-nn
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
   extracted: !!binary |
      MWkgICAgICAgICAgICAgICAgICAgICAgAAAAAAAAAAAAAAAA
   kept: !!binary |
      MWkgICAgICAgICAgICAgICAgICAgICAgAAAAAAAAAAAAAAAA
   seconds: 0.
   min_label_purity: 0.
   editing_k: 0
   editing_min_agreeing: 0
   held_out_split: ""
   held_out_accuracy: -1.
nn:
   k: 1
   sigma_factor: 1.5000000000000000e+00
   trees: 4
   checks: 64
   typical_distance: 2.3470234870910645e+00
   descriptors: !!opencv-matrix
      rows: 6
      cols: 36
      dt: f
      data: !!binary |
         MWYgICAgICAgICAgICAgICAgICAgICAgxn7wPrw8RT/okF4/XRUOP2stHj+8fF4/
         hpIYP+Xzqj5UrgY/h7elPn/AsD6INFk98DLvPlJiZD/SMGo+wJvbPhCevjz4RlA/
         pM0nPor/ZT9EXYw+RjpFP0gKOD8qAWI+lcwPP56JZj+uhbk+L3vfPiwOuT265zM/
         iCNwP/xFKz6N7zY/JRoKPzq/aj7Klws/gmlzP3iKIj+uQxw/BsU6P4pMUT9gHH49
         E/0dP1Y6Xj5nrIQ+T/ZqPzzSDD5KEYE+qrGZPmu8bD/82Yc+xKrtPWoqQz7gVy48
         cvokPrBgdz3Op5A+JOUHPqCtST7EyWg/ROzXPT8hBz9Xrsg+DP9lPv0Sej/cWRo+
         kHGNPh5DcT7VUTM/sw5jP7opEj9AWs0+vVGCPrRYKT8okrU++GMUPaB5Kj8krRk+
         QAxUP1jcYD0W4U8/ygzePtU0Lj9kTng/PN9/P4UBoT52zVk+8CImPtbvDT4hc9o+
         AFEXPgNoJT+1Xzs/q1LoPjzcHj9WxKQ+AnJtPyhJFD/kPRM+vFI1Pp4nVT/q7JY+
         PGePPQBpQjwCFic/YCBmPNYOeD9B1SI/Umd2P/HVtz46WRc/Hqt2P8L0dD40SVk+
         XFqvPVbyZj50VoM+HEAOPiJbJj/Q2jw9psJaP/TLSj9+7Sc/To4dPxh2vD5UwrQ+
         e0pQP1yr5T2AMAo/uGwYP5gFuz6OF4w+EELnPk2bvz62yIw+Pe0iP2jBDT+FElQ/
         qvHZPkeD9D7s744+AYKFPi7ODT4e7Hc/tHyTPqCJpzyo6yE995TIPozUTT8dRwI/
         Ksd+PmK8Wz8BDRE/81ZJP1I3jz5L8qk+iQAUP2ygzz3WyHw/6A4zPTOQbz+k5sA9
         sjJLP6pGfz/8Zt0++tALP7SR7D1IXX0/AbVvP96tfz6mIy0/BFOtPSriOj9AAh8/
         eiefPglSej8AZA49DsA1PzMULz+YtTE/lEzvPv3KEz/F0kI/oCW7POcmHj+Qip49
         bBp6PlDYuz5znHA/qCVJP8bPMD/IoGE/w0rfPny8aD99ryk/rg0MP+j8dz9Rofw+
         yEucPoR3Uj+SfAI//U7APm/IBD93ZQQ/Rv5BP7zDnz3AOs08iqN+PxKTWz+S62M/
         Ph1WPznXID+BHOs+sbYVP2oTWj/gqXI+
   labels: !!opencv-matrix
      rows: 6
      cols: 1
      dt: i
      data: !!binary |
         MWkgICAgICAgICAgICAgICAgICAgICAgAQAAAAIAAAADAAAAAQAAAAIAAAADAAAA
