# loupe_assembly: the procedures (paper 000's alignment, paper 002's AR peg-in-hole, the Jacobian
# calibration run), sessions and reports. Composes tracking, calib and hw.
loupe_add_module(loupe_assembly loupe_tracking loupe_calib loupe_hw loupe_render loupe_core)
