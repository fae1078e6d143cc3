#pragma once
// Telecentric (affine) microscope intrinsics: rays are parallel to the camera's z axis and
//   u = sx * x_cam + cx,  v = sy * y_cam + cy   (x_cam, y_cam in mm; sx, sy in px/mm).
#include <Eigen/Core>

namespace loupe {

struct TelecentricIntrinsics {
  double sx = 1.0, sy = 1.0;  // px per mm
  double cx = 0.0, cy = 0.0;  // px

  Eigen::Vector2d project(const Eigen::Vector3d& point_in_cam) const {
    return {sx * point_in_cam.x() + cx, sy * point_in_cam.y() + cy};
  }
  // Pixel -> the point on the camera's z = 0 plane it sees; the ray direction is +z.
  Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const {
    return {(pixel.x() - cx) / sx, (pixel.y() - cy) / sy, 0.0};
  }
};

}  // namespace loupe
