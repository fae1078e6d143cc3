// Analytic interaction matrices: see interaction_matrix.h.
#include "tracking/interaction_matrix.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace loupe::tracking {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return s;
}

// d(x'', y'') / d(x', y') of OpenCV's distortion (pinhole_camera.h).
Eigen::Matrix2d distortion_jacobian(const PinholeIntrinsics& k, double x, double y) {
  const double k1 = k.distortion[0], k2 = k.distortion[1], p1 = k.distortion[2],
               p2 = k.distortion[3], k3 = k.distortion[4];
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double d_radial = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d radial / d r2
  Eigen::Matrix2d j;
  j(0, 0) = radial + 2 * x * x * d_radial + 2 * p1 * y + 6 * p2 * x;
  j(0, 1) = 2 * x * y * d_radial + 2 * p1 * x + 2 * p2 * y;
  j(1, 0) = 2 * x * y * d_radial + 2 * p1 * x + 2 * p2 * y;
  j(1, 1) = radial + 2 * y * y * d_radial + 6 * p1 * y + 2 * p2 * x;
  return j;
}

}  // namespace

Eigen::Matrix<double, 2, 3> pixel_jacobian(const Camera& camera, const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 2, 3> j = Eigen::Matrix<double, 2, 3>::Zero();
  if (!camera.is_pinhole()) {
    const TelecentricIntrinsics& t = camera.telecentric();
    j(0, 0) = t.sx;
    j(1, 1) = t.sy;
    return j;
  }
  if (!(p.z() > 0)) {
    std::ostringstream m;
    m << "interaction matrix: point (" << p.transpose() << ") mm is behind camera " << camera.name;
    throw Error(m.str());
  }
  const PinholeIntrinsics& k = camera.pinhole();
  const double iz = 1.0 / p.z();
  const double x = p.x() * iz, y = p.y() * iz;
  Eigen::Matrix<double, 2, 3> d_norm;
  d_norm << iz, 0, -x * iz, 0, iz, -y * iz;
  Eigen::Matrix2d kk;
  kk << k.fx, k.s, 0, k.fy;
  if (k.has_distortion()) return kk * distortion_jacobian(k, x, y) * d_norm;
  return kk * d_norm;
}

Eigen::Matrix<double, 3, 6> point_velocity_matrix(const Eigen::Vector3d& x, const Eigen::Vector3d& c) {
  Eigen::Matrix<double, 3, 6> m;
  m.leftCols<3>().setIdentity();
  m.rightCols<3>() = -skew(x - c);
  return m;
}

Matrix26 point_interaction_matrix(const Camera& camera, const Eigen::Vector3d& x,
                                  const Eigen::Vector3d& c) {
  const Eigen::Vector3d p = camera.cam_from_world * x;
  return pixel_jacobian(camera, p) * camera.cam_from_world.linear() * point_velocity_matrix(x, c);
}

Matrix16 point_to_line_interaction_matrix(const Camera& camera, const Eigen::Vector3d& x,
                                          const Eigen::Vector3d& c, const Eigen::Vector2d& n) {
  const Eigen::Vector3d p = camera.cam_from_world * x;
  // a = (J R)^T n: the world direction along which a point's motion moves the distance.
  const Eigen::Vector3d a =
      camera.cam_from_world.linear().transpose() * (pixel_jacobian(camera, p).transpose() * n);
  Matrix16 row;
  row.leftCols<3>() = a.transpose();
  row.rightCols<3>() = (x - c).cross(a).transpose();  // a . (w x r) = w . (r x a)
  return row;
}

Eigen::Matrix<double, 2, 9> ndc_interaction_matrix(const VirtualCamera& camera,
                                                   const Eigen::Vector3d& x,
                                                   const Eigen::Vector3d& c) {
  const Eigen::Matrix3d eye_from_world_r = camera.world_from_eye_rotation().transpose();
  const Eigen::Vector3d x_eye = eye_from_world_r * (x - camera.eye);
  const Eigen::Matrix4d pp = camera.projection_matrix();
  const Eigen::Vector4d clip = pp * x_eye.homogeneous();
  const double w = clip.w();
  if (w == 0.0 || !std::isfinite(w)) {
    std::ostringstream m;
    m << "ndc interaction matrix: point (" << x.transpose() << ") mm lies in the eye plane (w_c = 0)";
    throw Error(m.str());
  }
  // d(x_n, y_n) / d clip(x, y, w).
  Eigen::Matrix<double, 2, 4> d_ndc = Eigen::Matrix<double, 2, 4>::Zero();
  d_ndc(0, 0) = 1.0 / w;
  d_ndc(0, 3) = -clip.x() / (w * w);
  d_ndc(1, 1) = 1.0 / w;
  d_ndc(1, 3) = -clip.y() / (w * w);
  const Eigen::Matrix<double, 2, 3> d_world =
      d_ndc * pp.topLeftCorner<4, 3>() * eye_from_world_r;  // d ndc / d X (world)
  Eigen::Matrix<double, 2, 9> m;
  m.leftCols<6>() = d_world * point_velocity_matrix(x, c);
  m.rightCols<3>() = -d_world;  // X_eye = R^T (X - E): moving the eye is moving X the other way
  return m;
}

Eigen::Isometry3d apply_twist(const Eigen::Isometry3d& world_from_model, const Vector6d& twist,
                              const Eigen::Vector3d& c) {
  const Eigen::Vector3d v = twist.head<3>(), w = twist.tail<3>();
  const double angle = w.norm();
  const Eigen::Matrix3d r =
      angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.linear() = r;
  delta.translation() = c - r * c + v;
  Eigen::Isometry3d out = delta * world_from_model;
  return out;
}

}  // namespace loupe::tracking
