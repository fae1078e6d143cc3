image_width: 2448
image_height: 2050
camera_name: ccd3
camera_matrix:
  rows: 3
  cols: 3
  data: [2000.0, 0.0, 1224.0, 0.0, 2000.0, 1025.0, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.05, 0.01, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [2000.0, 0.0, 1224.0, 0.0, 0.0, 2000.0, 1025.0, 0.0, 0.0, 0.0, 1.0, 0.0]
