#pragma once
// Intrinsics calibration files: OpenCV FileStorage YAML with the keys of OpenCV's calibration
// sample (image_width, image_height, board_width, board_height, square_size, flags, camera_matrix,
// distortion_coefficients, avg_reprojection_error, per_view_reprojection_errors,
// extrinsic_parameters), so that other tools read them, plus ours: the standard deviations of the
// intrinsics, the views used and those that failed (with the reason), and the hold-out check.
// Our square_size and the translations of extrinsic_parameters are in millimetres (the sample
// writes whatever unit it was given; its own left_intrinsics.yml is in metres).
#include <filesystem>

#include "calib/intrinsics_calibration.h"
#include "core/pinhole_camera.h"

namespace loupe::calib {

// Reads an intrinsics YAML (OpenCV calibration sample keys; ours or OpenCV's own left_intrinsics.yml).
// Throws loupe::Error naming the file and key when a key is missing or has the wrong shape.
struct IntrinsicsFile { PinholeIntrinsics intrinsics; int image_width = 0, image_height = 0;
                        double avg_reprojection_error = 0; };
IntrinsicsFile load_intrinsics_yaml(const std::filesystem::path& path);

// Writes the run atomically (temp file + rename; missing parent folders are created). Throws
// loupe::Error naming the file when it cannot be written.
void write_intrinsics_yaml(const std::filesystem::path& path, const IntrinsicsRun& run);

}  // namespace loupe::calib
