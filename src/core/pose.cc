#include "core/pose.h"

#include <cmath>
#include <limits>

namespace loupe {

Eigen::Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).matrix(); }
Eigen::Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).matrix(); }
Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).matrix(); }

Eigen::Matrix3d rotation_from_euler_zyx(double z_rad, double y_rad, double x_rad) {
  return rot_z(z_rad) * rot_y(y_rad) * rot_x(x_rad);
}

Eigen::Vector3d euler_zyx_from_rotation(const Eigen::Matrix3d& r) {
  // R = Rz(z) Ry(y) Rx(x): (r(2,1), r(2,2)) = cos(y) (sin(x), cos(x)). Given x, M = R Rx(x)^T =
  // Rz(z) Ry(y) has M(0,1) = -sin(z), M(1,1) = cos(z), M(2,0) = -sin(y), M(2,2) = cos(y); reading z
  // and y from M keeps the angles consistent with x, so they reproduce R to rounding even near
  // gimbal lock (asin(-r(2,0)) loses half the digits there, and a wide lock threshold a lot more).
  double x = 0.0;
  if (std::hypot(r(2, 1), r(2, 2)) > 4.0 * std::numeric_limits<double>::epsilon()) {
    x = std::atan2(r(2, 1), r(2, 2));
  }  // else gimbal lock: only z - x (or z + x) is defined; put it all in z.
  const double cx = std::cos(x), sx = std::sin(x);
  const double z = std::atan2(r(0, 2) * sx - r(0, 1) * cx, r(1, 1) * cx - r(1, 2) * sx);
  const double y = std::atan2(-r(2, 0), r(2, 1) * sx + r(2, 2) * cx);
  return {z, y, x};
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
