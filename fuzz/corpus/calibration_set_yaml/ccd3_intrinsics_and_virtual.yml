%YAML:1.0
---
format_version: 1
bench_name: "paper 002: AR-assisted peg-in-hole"
created_utc: "2026-12-22T02:30:00Z"
cameras:
   -
      name: CCD-3
      intrinsics:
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
         avg_reprojection_error: 0.21
      virtual:
         cam_from_world_mm: !!opencv-matrix
            rows: 4
            cols: 4
            dt: d
            data: [ 1., 0., 0., 0.1, 0., -1., 0., 0.2, 0., 0., -1., 60., 0., 0., 0., 1. ]
         camera_matrix: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ 2000., 0., 1224., 0., 2000., 1025., 0., 0., 1. ]
         psi_eye_mm: !!opencv-matrix
            rows: 3
            cols: 1
            dt: d
            data: [ 0.1, 0.2, 60. ]
         psi_alpha_rad: 3.14159
         psi_beta_rad: 0.
         psi_gamma_rad: 0.
         psi_alpha_x_px: 2000.
         psi_alpha_y_px: 2000.
         psi_s_px: 0.
         psi_u0_px: 1224.
         psi_v0_px: 1025.
         residual_px: 0.4
         check_point_error_px: 0.6
   -
      name: CCD-1
      intrinsics:
         image_width: 2448
         image_height: 2050
         camera_matrix: !!opencv-matrix
            rows: 3
            cols: 3
            dt: d
            data: [ 1500., 0., 1224., 0., 1500., 1025., 0., 0., 1. ]
         distortion_coefficients: !!opencv-matrix
            rows: 5
            cols: 1
            dt: d
            data: [ 0., 0., 0., 0., 0. ]
         avg_reprojection_error: 0.3
