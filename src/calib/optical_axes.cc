#include "calib/optical_axes.h"

#include <Eigen/Geometry>
#include <cmath>

#include "core/error.h"

namespace loupe::calib {

Eigen::Vector3d optical_axis(const Eigen::Matrix<double, 2, 3>& camera_rows) {
  // The cross product of the two rows spans the null space of a rank-2 2x3 matrix.
  const Eigen::Vector3d r0 = camera_rows.row(0).transpose();
  const Eigen::Vector3d r1 = camera_rows.row(1).transpose();
  const Eigen::Vector3d n = r0.cross(r1);
  if (n.norm() <= 1e-12 * r0.norm() * r1.norm() || n.norm() == 0.0) {
    throw Error("optical axis: the camera's two Jacobian rows are parallel (rank < 2)");
  }
  if (std::abs(n.z()) <= 1e-9 * n.norm()) {
    throw Error("optical axis: the axis lies in the manipulator's XY plane; it has no [A, B, 1] form");
  }
  return n / n.z();
}

Eigen::Vector2d view_direction(const Eigen::Matrix<double, 2, 3>& j2, const Eigen::Vector3d& axis) {
  const Eigen::Vector2d d = j2 * axis;
  if (d.norm() == 0.0) throw Error("view direction: the optical axis is C1's own (J2 V = 0)");
  return d.normalized();
}

}  // namespace loupe::calib
