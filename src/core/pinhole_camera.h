#pragma once
// Pinhole intrinsics with skew and OpenCV's 5-term distortion (k1, k2, p1, p2, k3), in OpenCV's
// pixel convention (centre of pixel (0,0) at (0,0)) and camera frame (x right, y down, z forward).
//   x' = x/z, y' = y/z, r2 = x'^2 + y'^2
//   x'' = x'(1 + k1 r2 + k2 r4 + k3 r6) + 2 p1 x'y' + p2 (r2 + 2x'^2)
//   y'' = y'(1 + k1 r2 + k2 r4 + k3 r6) + p1 (r2 + 2y'^2) + 2 p2 x'y'
//   u = fx x'' + s y'' + cx,  v = fy y'' + cy
// cv::projectPoints ignores the skew entry of its camera matrix; with s = 0 both agree exactly.
#include <Eigen/Core>
#include <array>

namespace loupe {

struct PinholeIntrinsics {
  double fx = 1.0, fy = 1.0, s = 0.0, cx = 0.0, cy = 0.0;
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1, k2, p1, p2, k3

  static PinholeIntrinsics from_K(const Eigen::Matrix3d& K,
                                  const std::array<double, 5>& distortion = {0, 0, 0, 0, 0});
  Eigen::Matrix3d K() const;
  bool has_distortion() const;

  // Normalised image point (x/z, y/z) -> distorted normalised point.
  Eigen::Vector2d distort(const Eigen::Vector2d& xy) const;
  // Inverse of distort() by Newton iterations (to ~1e-14 in normalised units).
  Eigen::Vector2d undistort(const Eigen::Vector2d& xy_distorted) const;

  // Camera-frame point -> pixel. Points with z <= 0 give NaN.
  Eigen::Vector2d project(const Eigen::Vector3d& point_in_cam) const;
  // Pixel -> unit ray direction in the camera frame (z > 0).
  Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const;
};

}  // namespace loupe
