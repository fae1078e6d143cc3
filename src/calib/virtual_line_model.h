#pragma once
// The measurement model of paper 002's step-wise virtual calibration (§III.B): the virtual
// camera's parameters Psi, the projection of model points through them, and the normal
// distances h of eq (9) between real image endpoints and projected model lines.
//
// Parameters (eq 10, with the two angles the stages add): the eye E (mm, world), the Euler
// angles alpha, beta, gamma (rad) of core/virtual_camera.h (world_from_eye = Rz(gamma) Ry(beta)
// Rx(alpha)), and the pinhole scale factors alpha_x, alpha_y and skew s of K (eq 7, px); the
// principal point (u0, v0) stays fixed. A world point X projects as
//   c = diag(1, -1, -1) R^T (X - E)          (OpenCV camera frame: the eye frame y/z flipped)
//   u = alpha_x c_x/c_z + s c_y/c_z + u0,  v = alpha_y c_y/c_z + v0,
// which is VirtualCamera::to_pinhole() of the same camera (exactly, for s = 0) in ideal pixels
// (no lens distortion: image points are undistorted with the step-1 intrinsics first).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "calib/line_pairs.h"
#include "core/pinhole_camera.h"
#include "core/virtual_camera.h"

namespace loupe::calib {

// Psi of eq (10) plus beta and gamma, in the order of the parameter vector below.
struct VirtualPsi {
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();  // E_x, E_y, E_z (mm)
  double alpha = 0.0, beta = 0.0, gamma = 0.0;    // rad
  double alpha_x = 1.0, alpha_y = 1.0, s = 0.0;   // px

  // [E_x, E_y, E_z, alpha, beta, gamma, alpha_x, alpha_y, s]
  Eigen::Matrix<double, 9, 1> vector() const;
  static VirtualPsi from_vector(const Eigen::Matrix<double, 9, 1>& v);
};

// Indices into VirtualPsi::vector().
enum PsiIndex : int { kEx = 0, kEy, kEz, kAlpha, kBeta, kGamma, kAlphaX, kAlphaY, kSkew, kPsiSize };
// "Ex_mm", "Ey_mm", "Ez_mm", "alpha_rad", "beta_rad", "gamma_rad", "alpha_x_px", "alpha_y_px", "s_px".
const char* psi_name(int index);

// The pinhole camera (ideal: no distortion) of psi with principal point (u0, v0).
PinholeView pinhole_from_psi(const VirtualPsi& psi, double u0, double v0);
// Inverse of pinhole_from_psi (Euler angles as core/pose.h extracts them); distortion ignored.
VirtualPsi psi_from_pinhole(const PinholeIntrinsics& intrinsics, const Eigen::Isometry3d& cam_from_world);
// The paper's virtual camera (eqs 1-5) of psi for a window of width x height pixels. Throws
// loupe::Error if s != 0 (the OpenGL camera has no skew).
VirtualCamera virtual_camera_from_psi(const VirtualPsi& psi, double u0, double v0, int width,
                                      int height, double near_mm, double far_mm);

// Ideal pixel of a world point through psi (see the header comment). Points behind the camera
// give non-finite or mirrored values, as the formula does.
Eigen::Vector2d project_psi(const VirtualPsi& psi, double u0, double v0, const Eigen::Vector3d& point);

// Eq (9): the normal distance of (u, v) from the line through the projected endpoints
// (x_s1, y_s1), (x_s2, y_s2): (A u + B v + C) / M with A = y_s2 - y_s1, B = x_s1 - x_s2,
// C = x_s2 y_s1 - x_s1 y_s2, M = sqrt(A^2 + B^2). Signed (positive on the side of (A, B)).
double normal_distance_eq9(const Eigen::Vector2d& xs1, const Eigen::Vector2d& xs2,
                           const Eigen::Vector2d& uv);

// h of eq (11) for every pair: {h_1j, h_2j} (px), in pair order.
std::vector<std::array<double, 2>> normal_distances(const VirtualPsi& psi, double u0, double v0,
                                                    const std::vector<LinePair>& pairs);

// The stacked H of eq (11) (2N values, pair by pair) divided by sigma_px, and its Jacobian with
// respect to the chosen entries of psi.vector() (columns in the order of `active`). The
// Jacobian is exact (forward-mode automatic differentiation). Pass jacobian = nullptr to skip it.
void weighted_residuals(const VirtualPsi& psi, double u0, double v0,
                        const std::vector<LinePair>& pairs, double sigma_px,
                        const std::vector<int>& active, Eigen::VectorXd* residuals,
                        Eigen::MatrixXd* jacobian);

// Image points and segments mapped to ideal pixels: undistorted with the intrinsics'
// distortion and re-projected with their own K (so the K of the intrinsics stays valid). A
// camera without distortion leaves the set unchanged.
LinePairSet undistort_line_pairs(const LinePairSet& set, const PinholeIntrinsics& intrinsics);
Eigen::Vector2d ideal_pixel(const PinholeIntrinsics& intrinsics, const Eigen::Vector2d& pixel);

// Eq (19) on check points: per point |project(X) - image| (ideal px) and average_of() gives their mean (0 if none).
std::vector<double> check_point_errors(const VirtualPsi& psi, double u0, double v0,
                                       const std::vector<CheckPoint>& points);
double average_of(const std::vector<double>& values);

}  // namespace loupe::calib
