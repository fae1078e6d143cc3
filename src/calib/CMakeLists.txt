# loupe_calib: estimators of the calibrations (Zhang intrinsics, the step-wise virtual camera, the
# image Jacobians and optical axes) and the calibration set file. Only render and core below;
# whatever moves stages to feed them is a procedure in assembly.
loupe_add_module(loupe_calib loupe_render loupe_core)
