%YAML:1.0
---
image_width: 2448
image_height: 2050
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2000., 0., 1224., 0., 2000., 1025., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.05, 0.01, 0., 0., 0. ]
