%YAML:1.0
---
format_version: 1
bench_name: "paper 000: alignment of long cylindrical components under three microscopes"
created_utc: "2026-12-22T02:24:17Z"
cameras:
   []
jacobians:
   J1_rad_per_rad: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
      data: [ 8.0467957826597623e-03, 4.6214011087786978e-02,
          -1.0306563728750611e+00, -3.1027729541890144e-02,
          1.0043579779034213e+00, -1.5985710936990902e-03,
          -9.9909535700547336e-01, -2.6238414033357436e-02,
          2.5938512040085907e-02 ]
   J1_rms_residual_rad: 7.0597730406637711e-04
   J1_samples: 6
   J2_px_per_mm: !!opencv-matrix
      rows: 2
      cols: 3
      dt: d
      data: [ 4.3403593570343793e+02, 4.1688992786750595e-01,
          6.1919019580528800e-01, -4.3304891337569962e-01,
          -4.3631917009626579e+02, -7.9675257720471837e-01 ]
   J2_rms_residual_px: 2.1826744440025449e-02
   J2_samples: 6
   J3_px_per_mm: !!opencv-matrix
      rows: 4
      cols: 3
      dt: d
      data: [ 4.3394287193659557e+02, 5.8998290740257149e+00,
          1.5754452569399287e+00, 1.3987421109806055e+00,
          -4.1046166751476667e+00, -4.3354214285083555e+02,
          -7.0882566163163374e-01, 4.3671757050901664e+02,
          -6.4071689994449321e-01, 4.5503456962131814e+00,
          1.1870199290797243e-01, -4.2523431102454299e+02 ]
   J3_rms_residual_px: 6.4814513057418710e-01
   J3_samples: 6
   V2: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 1.4258004377584921e+00, -1.0513717842389336e+02, 1. ]
   V3: !!opencv-matrix
      rows: 3
      cols: 1
      dt: d
      data: [ 9.3446995359896150e+01, 1.5313866381758115e-01, 1. ]
   V2_prime: !!opencv-matrix
      rows: 2
      cols: 1
      dt: d
      data: [ 1.2547795340149562e-02, 9.9992127331710556e-01 ]
   V3_prime: !!opencv-matrix
      rows: 2
      cols: 1
      dt: d
      data: [ 9.9999644964829693e-01, -2.6647121422699602e-03 ]
