#pragma once
// Paper 002's step-wise nonlinear line-based virtual-camera calibration (§III.B, eqs 9-12).
//
// From N >= 4 pairs of a real image segment and a model 3D segment, and the step-1 intrinsics
// (principal point (u0, v0) kept fixed, lens distortion applied to the image points first):
//   1. a start: the closed-form linear initialisation (beta = gamma = 0; virtual_linear_init.h),
//      or a given psi;
//   2. weighted Gauss-Newton (eq 12) on the normal distances h of eq (9), in three stages:
//      "alpha": Psi = (E_x, E_y, E_z, alpha, alpha_x, alpha_y, s) (beta, gamma held);
//      "beta":  Psi + beta;  "gamma": Psi + beta + gamma;
//   3. on request, a general refinement ("full") of the 6-DOF pose (rotation as a local
//      increment, no Euler angles) and all of K including (u0, v0), by Levenberg-Marquardt.
// Reported: h per endpoint, the average check-point error (eq 19), the parameter covariance of
// the last stage, and each stage's iterations. W = I / sigma^2 with sigma the endpoint noise.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "calib/line_pairs.h"
#include "calib/virtual_least_squares.h"
#include "calib/virtual_line_model.h"
#include "core/pinhole_camera.h"

namespace loupe::calib {

struct VirtualCalibrationOptions {
  double endpoint_sigma_px = 0.15;  // sigma of the image endpoints: W = I / sigma^2
  bool estimate_skew = true;        // s is part of the paper's Psi; false holds it at the start
  bool refine_full = false;         // add the general 6-DOF pose + K refinement
  // Covariance = variance factor * (J^T W J)^-1, the factor being |W^(1/2) H|^2 / (2N - p)
  // (a posteriori) when true and there is redundancy, else 1 (trust sigma).
  bool a_posteriori_variance = true;
  SolverOptions solver;  // each stage's solver limits
  LinePairLimits limits;
  void check() const;  // throws loupe::Error naming the bad option
};

struct VirtualCalibrationStage {
  std::string name;                     // "alpha", "beta", "gamma", "full" or "one-shot"
  std::vector<std::string> parameters;  // names with units (psi_name)
  int iterations = 0;
  double rms_before_px = 0.0, rms_after_px = 0.0;  // rms of h
  VirtualPsi psi_after;                            // Psi when the stage ended
  bool converged = false;
  std::string stop_reason;
};

struct VirtualCalibrationResult {
  std::string initialisation;  // "linear" or "given"
  VirtualPsi initial_psi;
  VirtualPsi psi;
  double u0 = 0.0, v0 = 0.0;  // as given, or as refined by "full"
  PinholeIntrinsics intrinsics;  // K of the result (alpha_x, s, u0; alpha_y, v0) + input distortion
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  std::vector<std::array<double, 2>> h_px;  // eq (9), per pair and endpoint (ideal px)
  double residual_px = 0.0;                 // rms of h
  std::vector<double> check_point_errors_px;
  std::optional<double> check_point_error_px;  // eq (19) average (when check points are given)
  std::vector<std::string> covariance_parameters;
  Eigen::MatrixXd covariance;  // over covariance_parameters (units as their names say)
  double variance_factor = 1.0;
  int covariance_rank = 0;
  std::vector<VirtualCalibrationStage> stages;
};

// Runs the whole calibration. `pairs` in image pixels (as detected, distortion included); the
// check points of the set, if any, give check_point_error_px. Throws loupe::Error for invalid
// input (too few pairs, degenerate segments, bad options, a start with the scene behind it).
VirtualCalibrationResult calibrate_virtual_camera(const LinePairSet& pairs,
                                                  const PinholeIntrinsics& intrinsics,
                                                  const std::optional<VirtualPsi>& start,
                                                  const VirtualCalibrationOptions& options = {});

// The pieces, for the one-shot baseline and the tests. `ideal` is already undistorted.
// The stages alone from `start`, on ideal pixels; fills psi, stages (not the report fields).
void run_virtual_stages(const LinePairSet& ideal, double u0, double v0, const VirtualPsi& start,
                        const VirtualCalibrationOptions& options, VirtualCalibrationResult& result);
// The general refinement: pose and K (u0, v0 included) by Levenberg-Marquardt; updates psi, u0,
// v0, appends the "full" stage and leaves the covariance of its 11 parameters
// (wx_rad, wy_rad, wz_rad: rotation increment; Ex_mm, Ey_mm, Ez_mm; fx_px, fy_px, s_px, cx_px, cy_px).
void refine_full_pose_and_k(const LinePairSet& ideal, const VirtualCalibrationOptions& options,
                            VirtualCalibrationResult& result);
// Fills h_px, residual_px, the check-point errors, intrinsics, cam_from_world and (unless
// refine_full set them) the covariance over the `active` psi entries.
void finish_virtual_result(const LinePairSet& ideal, const PinholeIntrinsics& input,
                           const std::vector<int>& active, const VirtualCalibrationOptions& options,
                           VirtualCalibrationResult& result);

// The psi indices the final stage estimates (all 9, or 8 without skew).
std::vector<int> all_psi_parameters(const VirtualCalibrationOptions& options);

}  // namespace loupe::calib
