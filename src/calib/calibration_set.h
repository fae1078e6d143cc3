#pragma once
// The calibration set (issue 4, §4): one file per bench holding every calibration loupe uses
// (camera intrinsics, the virtual cameras, the image Jacobians and optical axes of paper 000),
// versioned, timestamped, with residuals. OpenCV FileStorage YAML, so other tools read it; the
// intrinsics use the keys of OpenCV's calibration sample (camera_matrix, distortion_coefficients,
// avg_reprojection_error, ...), every other key that has a unit names it (J2_px_per_mm,
// residual_px). Written atomically (temp file + rename); loading validates every shape, value and
// unit and names the file and the key that is wrong.
//
// Layout:
//   format_version: 1
//   bench_name: "..."
//   created_utc: "2026-12-14T04:40:00Z"
//   cameras:
//     - name: CCD-3
//       intrinsics: {image_width, image_height, camera_matrix 3x3, distortion_coefficients 5x1,
//                    avg_reprojection_error (px)}                               (optional)
//       virtual: {cam_from_world_mm 4x4 (translation mm; with the bench's stages at their initial
//                 positions, for a camera a stage carries), camera_matrix 3x3,
//                 psi_eye_mm 3x1, psi_alpha_rad, psi_beta_rad, psi_gamma_rad, psi_alpha_x_px,
//                 psi_alpha_y_px, psi_s_px, psi_u0_px, psi_v0_px, residual_px,
//                 check_point_error_px (optional)}                             (optional)
//   jacobians:                                                                 (optional)
//     J1_rad_per_rad 3x3, J1_rms_residual_rad, J1_samples,
//     J2_px_per_mm 2x3, J2_rms_residual_px, J2_samples,
//     J3_px_per_mm 4x3, J3_rms_residual_px, J3_samples,
//     V2 3x1, V3 3x1 (optical axes, manipulator frame, unitless), V2_prime 2x1, V3_prime 2x1
//     (unit view directions in C1's image)
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "calib/virtual_line_model.h"
#include "core/pinhole_camera.h"

namespace loupe::calib {

inline constexpr int kCalibrationSetFormatVersion = 1;

struct CameraIntrinsicsEntry {
  PinholeIntrinsics intrinsics;  // K and the 5 distortion coefficients
  int image_width = 0, image_height = 0;
  double avg_reprojection_error_px = 0.0;
};

struct VirtualCameraEntry {
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();  // mm
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  VirtualPsi psi;  // rad and px inside (the file's keys say so)
  double u0_px = 0.0, v0_px = 0.0;
  double residual_px = 0.0;  // rms of eq (9)'s h
  std::optional<double> check_point_error_px;  // eq (19) average, when measured
};

struct CameraCalibration {
  std::string name;
  std::optional<CameraIntrinsicsEntry> intrinsics;
  std::optional<VirtualCameraEntry> virtual_camera;
};

// Paper 000's image Jacobians and optical axes, as plain matrices (filled by the Jacobian
// calibration; see image_jacobians.h and optical_axes.h for their meaning and signs).
struct ImageJacobiansEntry {
  Eigen::Matrix3d J1 = Eigen::Matrix3d::Zero();  // rad -> rad
  double J1_rms_residual_rad = 0.0;
  int J1_samples = 0;
  Eigen::Matrix<double, 2, 3> J2 = Eigen::Matrix<double, 2, 3>::Zero();  // mm -> px
  double J2_rms_residual_px = 0.0;
  int J2_samples = 0;
  Eigen::Matrix<double, 4, 3> J3 = Eigen::Matrix<double, 4, 3>::Zero();  // mm -> px
  double J3_rms_residual_px = 0.0;
  int J3_samples = 0;
  Eigen::Vector3d V2 = Eigen::Vector3d::Zero(), V3 = Eigen::Vector3d::Zero();
  Eigen::Vector2d V2_prime = Eigen::Vector2d::Zero(), V3_prime = Eigen::Vector2d::Zero();
};

struct CalibrationSet {
  int format_version = kCalibrationSetFormatVersion;
  std::string bench_name;
  std::string created_utc;  // ISO 8601, "YYYY-MM-DDTHH:MM:SSZ"; stamped by save when empty
  std::vector<CameraCalibration> cameras;
  std::optional<ImageJacobiansEntry> jacobians;

  // Throws loupe::Error listing the cameras there are when `name` is not one of them.
  const CameraCalibration& camera(const std::string& name) const;
  CameraCalibration& camera_or_add(const std::string& name);
};

// The current UTC time as "YYYY-MM-DDTHH:MM:SSZ".
std::string utc_timestamp_now();

// Checks the in-memory set as load does (shapes of K and poses, positive sizes, finite values,
// unique camera names); throws loupe::Error naming `where` and the key.
void validate_calibration_set(const CalibrationSet& set, const std::string& where);

// Writes atomically (validating first; stamps created_utc when empty). Throws loupe::Error
// naming the file when it cannot be written.
void save_calibration_set(const CalibrationSet& set, const std::filesystem::path& file);
// Reads and validates; every error names the file and the key ("set.yml: cameras[0].virtual.
// camera_matrix: expected a 3x3 matrix, got 3x4").
CalibrationSet load_calibration_set(const std::filesystem::path& file);
// The same from the YAML text (`name` stands for the file in errors).
CalibrationSet calibration_set_from_yaml(const std::string& yaml, const std::string& name);
std::string calibration_set_to_yaml(const CalibrationSet& set);

}  // namespace loupe::calib
