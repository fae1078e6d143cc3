%YAML:1.0---
image_width: 2448
image_height: 2050
camera_matrix: !!opencv-matrix
   rows: 3
   cols: ls: 1
   dt: d
   data: [ -0.05, 0.01, 0., 0., 0. ]
