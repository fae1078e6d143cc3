#include "core/pinhole_camera.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>

namespace loupe {

PinholeIntrinsics PinholeIntrinsics::from_K(const Eigen::Matrix3d& K,
                                            const std::array<double, 5>& distortion) {
  PinholeIntrinsics in;
  in.fx = K(0, 0);
  in.s = K(0, 1);
  in.cx = K(0, 2);
  in.fy = K(1, 1);
  in.cy = K(1, 2);
  in.distortion = distortion;
  return in;
}

Eigen::Matrix3d PinholeIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, s, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

bool PinholeIntrinsics::has_distortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

Eigen::Vector2d PinholeIntrinsics::distort(const Eigen::Vector2d& xy) const {
  const auto& [k1, k2, p1, p2, k3] = distortion;
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d PinholeIntrinsics::undistort(const Eigen::Vector2d& xy_distorted) const {
  if (!has_distortion()) return xy_distorted;
  Eigen::Vector2d xy = xy_distorted;
  for (int iter = 0; iter < 50; ++iter) {
    const Eigen::Vector2d residual = distort(xy) - xy_distorted;
    if (residual.norm() < 1e-15) break;
    // Central-difference Jacobian: distortion is a smooth polynomial, so this is ample.
    constexpr double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (distort(xy + Eigen::Vector2d(h, 0)) - distort(xy - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) = (distort(xy + Eigen::Vector2d(0, h)) - distort(xy - Eigen::Vector2d(0, h))) / (2 * h);
    xy -= J.partialPivLu().solve(residual);
  }
  return xy;
}

Eigen::Vector2d PinholeIntrinsics::project(const Eigen::Vector3d& p) const {
  if (!(p.z() > 0.0)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  const Eigen::Vector2d d = distort({p.x() / p.z(), p.y() / p.z()});
  return {fx * d.x() + s * d.y() + cx, fy * d.y() + cy};
}

Eigen::Vector3d PinholeIntrinsics::unproject(const Eigen::Vector2d& pixel) const {
  const double yd = (pixel.y() - cy) / fy;
  const double xd = (pixel.x() - cx - s * yd) / fx;
  const Eigen::Vector2d xy = undistort({xd, yd});
  return Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
}

}  // namespace loupe
