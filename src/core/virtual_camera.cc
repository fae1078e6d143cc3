#include "core/virtual_camera.h"

#include <cmath>
#include <numbers>
#include <string>

#include "core/error.h"
#include "core/pose.h"

namespace loupe {
namespace {

// OpenCV camera frame (y down, z forward) from the GL eye frame (y up, z backwards).
const Eigen::Matrix3d& flip_yz() {
  static const Eigen::Matrix3d f = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return f;
}

}  // namespace

void VirtualCamera::validate() const {
  const std::string who = "virtual camera: ";
  if (!(vfov > 0.0 && vfov < std::numbers::pi)) throw Error(who + "vfov must be in (0, pi) rad");
  if (!(aspect > 0.0 && std::isfinite(aspect))) throw Error(who + "aspect must be positive");
  if (!(near_mm > 0.0 && far_mm > near_mm && std::isfinite(far_mm))) {
    throw Error(who + "need 0 < near_mm < far_mm");
  }
  if (!(r_w > l_w && t_w > b_w)) throw Error(who + "viewport needs r_w > l_w and t_w > b_w");
  if (width <= 0 || height <= 0) throw Error(who + "width and height must be positive");
  if (!eye.allFinite() || !std::isfinite(alpha) || !std::isfinite(beta) || !std::isfinite(gamma)) {
    throw Error(who + "eye and angles must be finite");
  }
}

double VirtualCamera::p1() const { return 1.0 / (aspect * std::tan(vfov / 2.0)); }
double VirtualCamera::p2() const { return 1.0 / std::tan(vfov / 2.0); }

Eigen::Matrix3d VirtualCamera::world_from_eye_rotation() const {
  return rotation_from_euler_zyx(gamma, beta, alpha);
}

Eigen::Isometry3d VirtualCamera::world_from_eye() const {
  return make_isometry(world_from_eye_rotation(), eye);
}

Eigen::Isometry3d VirtualCamera::eye_from_world() const {
  // Rigid inverse written out so that it is exact to rounding: [R^T | -R^T E].
  const Eigen::Matrix3d rt = world_from_eye_rotation().transpose();
  return make_isometry(rt, -(rt * eye));
}

Eigen::Matrix4d VirtualCamera::view_matrix_in_camera() const { return world_from_eye().matrix(); }

Eigen::Matrix4d VirtualCamera::view_matrix() const { return eye_from_world().matrix(); }

Eigen::Matrix4d VirtualCamera::projection_matrix() const {
  const double n = near_mm, f = far_mm;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = p1();
  p(1, 1) = p2();
  p(2, 2) = (-f - n) / (f - n);
  p(2, 3) = -2.0 * f * n / (f - n);
  p(3, 2) = -1.0;
  return p;
}

Eigen::Matrix4d VirtualCamera::viewport_matrix() const {
  Eigen::Matrix4d v = Eigen::Matrix4d::Zero();
  v(0, 0) = (r_w - l_w) / 2.0;
  v(0, 3) = (r_w + l_w) / 2.0;
  v(1, 1) = (t_w - b_w) / 2.0;
  v(1, 3) = (t_w + b_w) / 2.0;
  v(3, 3) = 1.0;
  return v;
}

Eigen::Vector4d VirtualCamera::clip_from_world(const Eigen::Vector3d& p) const {
  return projection_matrix() * view_matrix() * p.homogeneous();
}

Eigen::Vector3d VirtualCamera::ndc_from_world(const Eigen::Vector3d& p) const {
  const Eigen::Vector4d c = clip_from_world(p);
  return c.head<3>() / c.w();
}

Eigen::Vector3d VirtualCamera::screen_from_world(const Eigen::Vector3d& p) const {
  // Eq (1): the division by w_c is applied after V, which is the same since V's last row is
  // (0, 0, 0, 1).
  const Eigen::Vector4d c = clip_from_world(p);
  const Eigen::Vector4d s = viewport_matrix() * c / c.w();
  return s.head<3>();
}

Eigen::Vector2d VirtualCamera::pixel_from_world(const Eigen::Vector3d& p) const {
  return pixel_from_window(screen_from_world(p).head<2>(), height);
}

PinholeView VirtualCamera::to_pinhole() const {
  validate();
  PinholeView out;
  PinholeIntrinsics& k = out.intrinsics;
  k.fx = (r_w - l_w) / 2.0 * p1();
  k.fy = (t_w - b_w) / 2.0 * p2();
  k.s = 0.0;
  k.cx = (r_w + l_w) / 2.0 - 0.5;
  k.cy = height - 0.5 - (t_w + b_w) / 2.0;
  const Eigen::Isometry3d e = eye_from_world();
  out.cam_from_world = make_isometry(flip_yz() * e.linear(), flip_yz() * e.translation());
  return out;
}

VirtualCamera VirtualCamera::from_pinhole(const PinholeIntrinsics& k,
                                          const Eigen::Isometry3d& cam_from_world, int width,
                                          int height, double near_mm, double far_mm) {
  const std::string who = "virtual camera from pinhole: ";
  if (!(k.fx > 0.0 && k.fy > 0.0)) throw Error(who + "fx and fy must be positive");
  if (std::abs(k.s) > 1e-12 * k.fx) {
    throw Error(who + "K has skew s = " + std::to_string(k.s) +
                "; the paper's virtual camera (002, eqs 1-5) cannot represent skew");
  }
  if (k.has_distortion()) {
    throw Error(who +
                "the camera has lens distortion; the paper's virtual camera (002, eqs 1-5) "
                "cannot represent it (undistort the images first)");
  }
  if (width <= 0 || height <= 0) throw Error(who + "width and height must be positive");

  VirtualCamera v;
  v.width = width;
  v.height = height;
  v.near_mm = near_mm;
  v.far_mm = far_mm;
  v.vfov = 2.0 * std::atan(height / (2.0 * k.fy));
  v.aspect = k.fy * width / (k.fx * height);
  // cx = (r+l)/2 - 0.5 and cy = height - 0.5 - (t+b)/2, with r - l = width and t - b = height.
  v.l_w = k.cx + 0.5 - width / 2.0;
  v.r_w = v.l_w + width;
  v.b_w = height / 2.0 - 0.5 - k.cy;
  v.t_w = v.b_w + height;

  const Eigen::Matrix3d eye_from_world_rot = flip_yz() * cam_from_world.linear();
  const Eigen::Vector3d eye_from_world_t = flip_yz() * cam_from_world.translation();
  const Eigen::Matrix3d world_from_eye_rot = eye_from_world_rot.transpose();
  v.eye = -(world_from_eye_rot * eye_from_world_t);
  const Eigen::Vector3d zyx = euler_zyx_from_rotation(world_from_eye_rot);
  v.gamma = zyx[0];
  v.beta = zyx[1];
  v.alpha = zyx[2];
  v.validate();
  return v;
}

Eigen::Vector2d pixel_from_window(const Eigen::Vector2d& w, int height) {
  return {w.x() - 0.5, height - w.y() - 0.5};
}

Eigen::Vector2d window_from_pixel(const Eigen::Vector2d& p, int height) {
  return {p.x() + 0.5, height - p.y() - 0.5};
}

Eigen::Matrix<double, 2, 3> interaction_matrix_eq15(const VirtualCamera& camera,
                                                    const Eigen::Vector3d& p) {
  if (camera.beta != 0.0 || camera.gamma != 0.0) {
    throw Error(
        "interaction_matrix_eq15: eq (15) of paper 002 holds only for beta = gamma = 0 "
        "(got beta = " +
        std::to_string(camera.beta) + ", gamma = " + std::to_string(camera.gamma) + " rad)");
  }
  const double ca = std::cos(camera.alpha), sa = std::sin(camera.alpha);
  const double P1 = camera.p1(), P2 = camera.p2();
  const Eigen::Vector3d d = p - camera.eye;  // x_o + g - E, componentwise
  const double xc = P1 * d.x();
  const double yc = P2 * (d.y() * ca + d.z() * sa);
  const double wc = d.y() * sa - d.z() * ca;
  Eigen::Matrix<double, 2, 3> l;
  l << xc * ca, -P1 * wc, xc * sa,  //
      wc * P2 * sa + yc * ca, 0.0, -wc * P2 * ca + yc * sa;
  return l / (wc * wc);
}

}  // namespace loupe
