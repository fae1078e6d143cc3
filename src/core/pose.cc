#include "core/pose.h"

#include <algorithm>
#include <cmath>

namespace loupe {

Eigen::Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).matrix(); }
Eigen::Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).matrix(); }
Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).matrix(); }

Eigen::Matrix3d rotation_from_euler_zyx(double z_rad, double y_rad, double x_rad) {
  return rot_z(z_rad) * rot_y(y_rad) * rot_x(x_rad);
}

Eigen::Vector3d euler_zyx_from_rotation(const Eigen::Matrix3d& r) {
  // R = Rz(z) Ry(y) Rx(x): r(2,0) = -sin(y), r(2,1) = cos(y) sin(x), r(2,2) = cos(y) cos(x),
  // r(1,0) = sin(z) cos(y), r(0,0) = cos(z) cos(y).
  const double sy = std::clamp(-r(2, 0), -1.0, 1.0);
  const double y = std::asin(sy);
  if (std::abs(sy) > 1.0 - 1e-12) {
    // Gimbal lock: only z - x (or z + x) is defined; put it all in z.
    const double z = std::atan2(-r(0, 1), r(1, 1));
    return {z, y, 0.0};
  }
  return {std::atan2(r(1, 0), r(0, 0)), y, std::atan2(r(2, 1), r(2, 2))};
}

Eigen::Isometry3d make_isometry(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation;
  t.translation() = translation;
  return t;
}

double rotation_angle(const Eigen::Matrix3d& r) {
  return Eigen::AngleAxisd(r).angle();
}

}  // namespace loupe
