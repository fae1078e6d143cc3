#pragma once
// Intrinsics calibration files: OpenCV FileStorage YAML with the keys of OpenCV's calibration
// sample (image_width, image_height, board_width, board_height, square_size, flags, camera_matrix,
// distortion_coefficients, avg_reprojection_error, per_view_reprojection_errors,
// extrinsic_parameters), so that other tools read them, plus ours: the standard deviations of the
// intrinsics, the views used and those that failed (with the reason), and the hold-out check.
// Our square_size and the translations of extrinsic_parameters are in millimetres (the sample
// writes whatever unit it was given; its own left_intrinsics.yml is in metres).
// ROS camera_info YAML (camera_calibration's ost.yaml) is read too, and written for ROS tools.
#include <filesystem>
#include <optional>
#include <string>

#include "calib/intrinsics_calibration.h"
#include "core/pinhole_camera.h"

namespace loupe::calib {

// What an intrinsics file gives. Only camera_matrix and distortion_coefficients are required: they
// are the camera model. The image size is optional because nothing that reads these files needs
// it to use the model (calib virtual only copies it into its report); when given, both
// image_width and image_height must be. avg_reprojection_error is optional (OpenCV's own files
// and ours write it; a hand-made or ROS file need not).
struct IntrinsicsFile {
  PinholeIntrinsics intrinsics;
  std::optional<int> image_width, image_height;  // both or neither
  std::optional<double> avg_reprojection_error;  // px
  std::string camera_name;                       // ROS camera_name; empty when absent
};

// Reads an intrinsics YAML in either of two formats, told apart by the first line:
// - OpenCV FileStorage (first line %YAML:1.0): the calibration sample's keys, as ours and OpenCV's
//   own left_intrinsics.yml have them;
// - ROS camera_info YAML (plain YAML, no header: camera_calibration's ost.yaml, camera_info_manager
//   files): image_width, image_height, camera_name, camera_matrix / distortion_coefficients /
//   rectification_matrix / projection_matrix as {rows, cols, data}, and distortion_model, which
//   must be plumb_bob (5 terms) or rational_polynomial (8, with k4-k6 zero); absent, plumb_bob is
//   assumed, as ROS's own parser does. R and P are checked for shape only: K and D are the model.
// cv::FileStorage does not open a file without the %YAML header, so the ROS format has a small
// parser of its own (block maps, flow sequences, plain and quoted scalars, comments).
// Throws loupe::Error naming the file and key (and the line, for ROS files) when a key is missing
// or has the wrong shape.
IntrinsicsFile load_intrinsics_yaml(const std::filesystem::path& path);

// Writes the run atomically (temp file + rename; missing parent folders are created). Throws
// loupe::Error naming the file when it cannot be written.
void write_intrinsics_yaml(const std::filesystem::path& path, const IntrinsicsRun& run);

// Writes a ROS camera_info YAML as camera_calibration does (plumb_bob; R = I; P = [K | 0], the
// undistorted image keeping K), atomically. camera_name: letters, digits and _ - . / only (ROS's
// names), so that it stays a plain YAML scalar. Throws loupe::Error naming the file or the bad
// argument.
void write_ros_camera_info_yaml(const std::filesystem::path& path, const std::string& camera_name,
                                const PinholeIntrinsics& intrinsics, cv::Size image_size);

}  // namespace loupe::calib
