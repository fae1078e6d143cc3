#include "core/virtual_camera.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "core/pose.h"
#include "core/units.h"

namespace loupe {
namespace {

using ::testing::HasSubstr;

class Rng {
 public:
  explicit Rng(unsigned seed) : gen_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(gen_); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<>(lo, hi)(gen_); }

 private:
  std::mt19937 gen_;
};

// A random camera whose viewport is the size of the window (the form from_pinhole produces),
// shifted off centre, with angles in the canonical ranges of euler_zyx_from_rotation.
VirtualCamera random_camera(Rng& rng) {
  VirtualCamera v;
  v.eye = {rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100)};
  v.alpha = rng.uniform(-3.1, 3.1);
  v.beta = rng.uniform(-1.4, 1.4);
  v.gamma = rng.uniform(-3.1, 3.1);
  v.vfov = rng.uniform(0.02, 1.5);
  v.aspect = rng.uniform(0.5, 2.0);
  v.near_mm = rng.uniform(0.5, 10);
  v.far_mm = rng.uniform(200, 2000);
  v.width = rng.integer(320, 2448);
  v.height = rng.integer(240, 2050);
  v.l_w = rng.uniform(-200, 200);
  v.r_w = v.l_w + v.width;
  v.b_w = rng.uniform(-200, 200);
  v.t_w = v.b_w + v.height;
  return v;
}

// A world point inside the view volume of `v` (in front of the eye, within the field of view).
Eigen::Vector3d random_visible_point(const VirtualCamera& v, Rng& rng) {
  const double depth = rng.uniform(v.near_mm, v.far_mm);
  const double half_h = depth * std::tan(v.vfov / 2);
  const double half_w = half_h * v.aspect;
  const Eigen::Vector3d in_eye(rng.uniform(-half_w, half_w), rng.uniform(-half_h, half_h), -depth);
  return v.world_from_eye() * in_eye;
}

Eigen::Isometry3d random_pose(Rng& rng) {
  Eigen::Quaterniond q(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1),
                       rng.uniform(-1, 1));
  q.normalize();
  return make_isometry(q.toRotationMatrix(),
                       {rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(100, 300)});
}

TEST(VirtualCameraTest, MatricesFollowEquations2To5) {
  VirtualCamera v;
  v.vfov = deg_to_rad(90);
  v.aspect = 2.0;
  v.near_mm = 1.0;
  v.far_mm = 3.0;
  v.l_w = 10;
  v.r_w = 30;
  v.b_w = 4;
  v.t_w = 8;
  Eigen::Matrix4d p_expected;
  p_expected << 0.5, 0, 0, 0,  //
      0, 1, 0, 0,              //
      0, 0, -2, -3,            //
      0, 0, -1, 0;
  EXPECT_LT((v.projection_matrix() - p_expected).norm(), 1e-15);
  Eigen::Matrix4d v_expected;
  v_expected << 10, 0, 0, 20,  //
      0, 2, 0, 6,              //
      0, 0, 0, 0,              //
      0, 0, 0, 1;
  EXPECT_EQ(v.viewport_matrix(), v_expected);

  v.eye = {1, 2, 3};
  v.alpha = 0.3;
  v.beta = -0.2;
  v.gamma = 0.7;
  const Eigen::Matrix3d r = rot_z(0.7) * rot_y(-0.2) * rot_x(0.3);
  const Eigen::Matrix4d mvo = v.view_matrix_in_camera();
  EXPECT_LT((mvo.topLeftCorner<3, 3>() - r).norm(), 1e-15);
  EXPECT_EQ(Eigen::Vector3d(mvo.topRightCorner<3, 1>()), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(mvo.row(3), Eigen::RowVector4d(0, 0, 0, 1));
  EXPECT_LT((v.view_matrix() * mvo - Eigen::Matrix4d::Identity()).norm(), 1e-15);
}

TEST(VirtualCameraTest, ScreenFromWorldIsEquation1) {
  Rng rng(1);
  for (int i = 0; i < 100; ++i) {
    const VirtualCamera v = random_camera(rng);
    const Eigen::Vector3d p = random_visible_point(v, rng);
    const Eigen::Vector4d h =
        v.viewport_matrix() * v.projection_matrix() * v.view_matrix() * p.homogeneous();
    const Eigen::Vector4d expected = h / v.clip_from_world(p).w();
    const Eigen::Vector3d s = v.screen_from_world(p);
    EXPECT_LT((s - expected.head<3>()).norm(), 1e-9);
    EXPECT_NEAR(expected.w(), 1.0, 1e-15);
    EXPECT_EQ(s.z(), 0.0);  // V's third row is zero as printed
    // Visible points land inside the viewport and have NDC depth in [-1, 1].
    const Eigen::Vector3d n = v.ndc_from_world(p);
    EXPECT_LE(std::abs(n.x()), 1.0 + 1e-12);
    EXPECT_LE(std::abs(n.y()), 1.0 + 1e-12);
    EXPECT_LE(std::abs(n.z()), 1.0 + 1e-12);
    EXPECT_NEAR(s.x(), (v.r_w - v.l_w) / 2 * n.x() + (v.r_w + v.l_w) / 2, 1e-9);
    EXPECT_NEAR(s.y(), (v.t_w - v.b_w) / 2 * n.y() + (v.t_w + v.b_w) / 2, 1e-9);
  }
}

TEST(VirtualCameraTest, NearAndFarPlanesMapToMinusOneAndOne) {
  VirtualCamera v;
  v.eye = {0, 0, 5};
  v.near_mm = 2;
  v.far_mm = 50;
  // alpha = beta = gamma = 0: the camera looks along -Z_w.
  EXPECT_NEAR(v.ndc_from_world({0, 0, 3}).z(), -1.0, 1e-14);
  EXPECT_NEAR(v.ndc_from_world({0, 0, -45}).z(), 1.0, 1e-14);
  EXPECT_NEAR(v.clip_from_world({0, 0, -45}).w(), 50.0, 1e-12);  // w_c = -z_eye
}

TEST(VirtualCameraTest, WindowPixelConversion) {
  const int h = 480;
  // The top-left pixel of the window is GL row h-1 (centre y = h - 0.5).
  EXPECT_EQ(pixel_from_window({0.5, h - 0.5}, h), Eigen::Vector2d(0, 0));
  EXPECT_EQ(pixel_from_window({0.5, 0.5}, h), Eigen::Vector2d(0, h - 1));
  EXPECT_EQ(pixel_from_window({640.0, 0.0}, h), Eigen::Vector2d(639.5, h - 0.5));
  EXPECT_EQ(window_from_pixel({12.25, 100.75}, h), Eigen::Vector2d(12.75, 378.75));
  EXPECT_EQ(pixel_from_window(window_from_pixel({12.25, 100.75}, h), h),
            Eigen::Vector2d(12.25, 100.75));
}

TEST(VirtualCameraTest, ToPinholeFormulas) {
  VirtualCamera v;
  v.vfov = deg_to_rad(60);
  v.aspect = 1.25;
  v.l_w = 3;
  v.r_w = 643;
  v.b_w = -7;
  v.t_w = 473;
  v.width = 640;
  v.height = 480;
  const PinholeView ph = v.to_pinhole();
  const double p2 = 1 / std::tan(deg_to_rad(30));
  EXPECT_NEAR(ph.intrinsics.fx, 320 * p2 / 1.25, 1e-12);
  EXPECT_NEAR(ph.intrinsics.fy, 240 * p2, 1e-12);
  EXPECT_EQ(ph.intrinsics.cx, 322.5);
  EXPECT_EQ(ph.intrinsics.cy, 480 - 0.5 - 233);
  EXPECT_EQ(ph.intrinsics.s, 0.0);
  EXPECT_FALSE(ph.intrinsics.has_distortion());
  // Identity view: OpenCV's camera frame is the eye frame with y and z flipped.
  EXPECT_LT(
      (ph.cam_from_world.matrix() - Eigen::Vector4d(1, -1, -1, 1).asDiagonal().toDenseMatrix())
          .norm(),
      1e-15);
}

TEST(VirtualCameraTest, PinholePixelsAgreeWithVirtualCamera) {
  Rng rng(2);
  for (int i = 0; i < 200; ++i) {
    VirtualCamera v = random_camera(rng);
    if (i % 2 == 1) {
      // A viewport of any size, not only the window's.
      v.l_w = rng.uniform(-300, 300);
      v.r_w = v.l_w + rng.uniform(100, 3000);
      v.b_w = rng.uniform(-300, 300);
      v.t_w = v.b_w + rng.uniform(100, 3000);
    }
    const PinholeView ph = v.to_pinhole();
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d p = random_visible_point(v, rng);
      const Eigen::Vector2d expected = ph.intrinsics.project(ph.cam_from_world * p);
      const Eigen::Vector2d got = v.pixel_from_world(p);
      EXPECT_LT((got - expected).norm(), 1e-9) << "camera " << i << " point " << k;
    }
  }
}

TEST(VirtualCameraTest, RoundTripVirtualPinholeVirtual) {
  Rng rng(3);
  for (int i = 0; i < 200; ++i) {
    const VirtualCamera v = random_camera(rng);
    const PinholeView ph = v.to_pinhole();
    const VirtualCamera w = VirtualCamera::from_pinhole(ph.intrinsics, ph.cam_from_world, v.width,
                                                        v.height, v.near_mm, v.far_mm);
    EXPECT_LT((w.view_matrix() - v.view_matrix()).cwiseAbs().maxCoeff(), 1e-12) << i;
    EXPECT_LT((w.view_matrix_in_camera() - v.view_matrix_in_camera()).cwiseAbs().maxCoeff(), 1e-12)
        << i;
    EXPECT_LT((w.projection_matrix() - v.projection_matrix()).cwiseAbs().maxCoeff(), 1e-12) << i;
    EXPECT_LT((w.viewport_matrix() - v.viewport_matrix()).cwiseAbs().maxCoeff(), 1e-12) << i;
    EXPECT_NEAR(w.alpha, v.alpha, 1e-12);
    EXPECT_NEAR(w.beta, v.beta, 1e-12);
    EXPECT_NEAR(w.gamma, v.gamma, 1e-12);
    EXPECT_NEAR(w.vfov, v.vfov, 1e-12);
    EXPECT_NEAR(w.aspect, v.aspect, 1e-12);
    EXPECT_EQ(w.width, v.width);
    EXPECT_EQ(w.height, v.height);
  }
}

TEST(VirtualCameraTest, RoundTripPinholeVirtualPinhole) {
  Rng rng(4);
  for (int i = 0; i < 200; ++i) {
    const int width = rng.integer(320, 2448), height = rng.integer(240, 2050);
    PinholeIntrinsics k;
    k.fx = rng.uniform(500, 20000);
    k.fy = k.fx * rng.uniform(0.8, 1.25);
    // Principal points well off centre, even outside the image.
    k.cx = rng.uniform(-0.2, 1.2) * width;
    k.cy = rng.uniform(-0.2, 1.2) * height;
    const Eigen::Isometry3d cam_from_world = random_pose(rng);
    const VirtualCamera v =
        VirtualCamera::from_pinhole(k, cam_from_world, width, height, 1.0, 1000.0);
    EXPECT_NEAR(v.r_w - v.l_w, width, 1e-9);
    EXPECT_NEAR(v.t_w - v.b_w, height, 1e-9);
    const PinholeView back = v.to_pinhole();
    EXPECT_NEAR(back.intrinsics.fx, k.fx, 1e-12 * k.fx);
    EXPECT_NEAR(back.intrinsics.fy, k.fy, 1e-12 * k.fy);
    EXPECT_NEAR(back.intrinsics.cx, k.cx, 1e-9);
    EXPECT_NEAR(back.intrinsics.cy, k.cy, 1e-9);
    EXPECT_EQ(back.intrinsics.s, 0.0);
    EXPECT_LT((back.cam_from_world.matrix() - cam_from_world.matrix()).cwiseAbs().maxCoeff(), 1e-12)
        << i;
    // Pixels of points in front of the camera agree.
    for (int j = 0; j < 10; ++j) {
      const Eigen::Vector3d in_cam(rng.uniform(-20, 20), rng.uniform(-20, 20),
                                   rng.uniform(50, 900));
      const Eigen::Vector3d p = cam_from_world.inverse() * in_cam;
      EXPECT_LT((v.pixel_from_world(p) - k.project(in_cam)).norm(), 1e-9);
    }
  }
}

TEST(VirtualCameraTest, FromPinholeRejectsSkewAndDistortion) {
  PinholeIntrinsics k;
  k.fx = 1000;
  k.fy = 1000;
  k.cx = 320;
  k.cy = 240;
  const Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  EXPECT_NO_THROW(VirtualCamera::from_pinhole(k, pose, 640, 480, 1, 100));
  k.s = 1e-10;  // 1e-13 fx: rounding noise, accepted
  EXPECT_NO_THROW(VirtualCamera::from_pinhole(k, pose, 640, 480, 1, 100));
  k.s = 0.5;
  try {
    VirtualCamera::from_pinhole(k, pose, 640, 480, 1, 100);
    FAIL() << "skew accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("skew"));
    EXPECT_THAT(e.what(), HasSubstr("cannot represent"));
  }
  k.s = 0;
  k.distortion = {0.01, 0, 0, 0, 0};
  try {
    VirtualCamera::from_pinhole(k, pose, 640, 480, 1, 100);
    FAIL() << "distortion accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("distortion"));
    EXPECT_THAT(e.what(), HasSubstr("cannot represent"));
  }
  k.distortion = {0, 0, 0, 0, 0};
  EXPECT_THROW(VirtualCamera::from_pinhole(k, pose, 0, 480, 1, 100), Error);
  EXPECT_THROW(VirtualCamera::from_pinhole(k, pose, 640, 480, 100, 1), Error);
  k.fy = -1000;
  EXPECT_THROW(VirtualCamera::from_pinhole(k, pose, 640, 480, 1, 100), Error);
}

TEST(VirtualCameraTest, ValidateRejectsBadParameters) {
  VirtualCamera v;
  EXPECT_NO_THROW(v.validate());
  VirtualCamera bad = v;
  bad.vfov = 0;
  EXPECT_THROW(bad.validate(), Error);
  bad = v;
  bad.vfov = kPi;
  EXPECT_THROW(bad.validate(), Error);
  bad = v;
  bad.aspect = -1;
  EXPECT_THROW(bad.validate(), Error);
  bad = v;
  bad.near_mm = 0;
  EXPECT_THROW(bad.validate(), Error);
  bad = v;
  bad.far_mm = bad.near_mm;
  EXPECT_THROW(bad.validate(), Error);
  bad = v;
  bad.r_w = bad.l_w;
  EXPECT_THROW(bad.to_pinhole(), Error);
  bad = v;
  bad.height = 0;
  EXPECT_THROW(bad.validate(), Error);
}

// Paper 002, Section II.C: camera 3 is installed with alpha = 45 deg, beta = gamma = 0.
TEST(VirtualCameraTest, PaperCamera3LooksFortyFiveDegreesBelowPlusY) {
  VirtualCamera v;
  v.alpha = deg_to_rad(45);
  v.eye = {0.9, -30, 5};
  const Eigen::Vector3d look = v.world_from_eye_rotation() * Eigen::Vector3d(0, 0, -1);
  EXPECT_LT((look - Eigen::Vector3d(0, std::sqrt(0.5), -std::sqrt(0.5))).norm(), 1e-15);
  EXPECT_NEAR(std::acos(look.dot(Eigen::Vector3d::UnitY())), deg_to_rad(45), 1e-12);
  EXPECT_LT(look.z(), 0.0);  // down (Z_w is up)
  // Image right (X_V) stays +X_w, image up (Y_V) tilts towards +Z_w.
  EXPECT_LT((v.world_from_eye_rotation().col(0) - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_GT(v.world_from_eye_rotation().col(1).z(), 0.0);
  // A point on the axis lands at the centre of the viewport.
  const Eigen::Vector3d s = v.screen_from_world(v.eye + 50 * look);
  EXPECT_NEAR(s.x(), (v.l_w + v.r_w) / 2, 1e-9);
  EXPECT_NEAR(s.y(), (v.b_w + v.t_w) / 2, 1e-9);
  // The OpenCV camera's optical axis (+z_cam) is the same direction.
  const PinholeView ph = v.to_pinhole();
  EXPECT_LT((ph.cam_from_world.linear().row(2).transpose() - look).norm(), 1e-15);
}

// Paper 002, eq (13) (beta = gamma = 0, object point X_o about the centroid G), with the sign of
// the E_z term of y_n corrected.
TEST(VirtualCameraTest, Equation13ClosedForms) {
  Rng rng(5);
  for (int i = 0; i < 100; ++i) {
    VirtualCamera v = random_camera(rng);
    v.beta = 0;
    v.gamma = 0;
    const double a = v.alpha, ca = std::cos(a), sa = std::sin(a);
    const double n = v.near_mm, f = v.far_mm;
    const double P1 = v.p1(), P2 = v.p2();
    const double k = (-f - n) / (f - n), m = -2 * f * n / (f - n);
    const Eigen::Vector3d g(rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50));
    const Eigen::Vector3d o(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
    const Eigen::Vector3d& e = v.eye;
    const double wc = o.y() * sa - o.z() * ca + e.z() * ca - e.y() * sa - g.z() * ca + g.y() * sa;
    const double xn = (P1 * o.x() + P1 * (g.x() - e.x())) / wc;
    const double yn = (P2 * ca * o.y() + P2 * sa * o.z() +
                       P2 * (g.y() * ca + g.z() * sa - e.y() * ca - e.z() * sa)) /
                      wc;
    const double zn = (-k * sa * o.y() + k * ca * o.z() + m +
                       k * (-e.z() * ca + e.y() * sa + g.z() * ca - g.y() * sa)) /
                      wc;
    const Eigen::Vector4d clip = v.clip_from_world(g + o);
    const Eigen::Vector3d ndc = v.ndc_from_world(g + o);
    const double tol = 1e-9 * (1 + std::abs(xn) + std::abs(yn) + std::abs(zn));
    EXPECT_NEAR(clip.w(), wc, 1e-10);
    EXPECT_NEAR(ndc.x(), xn, tol);
    EXPECT_NEAR(ndc.y(), yn, tol);
    EXPECT_NEAR(ndc.z(), zn, tol);
    // As printed, y_n has +E_z sin a: that differs from the chain whenever E_z sin a != 0.
    const double yn_printed = yn + 2 * P2 * e.z() * sa / wc;
    if (std::abs(2 * P2 * e.z() * sa / wc) > 1e-6) {
      EXPECT_GT(std::abs(ndc.y() - yn_printed), 1e-7);
    }
  }
}

// Paper 002, eq (15) against central differences of the NDC coordinates.
TEST(VirtualCameraTest, Equation15MatchesFiniteDifferences) {
  Rng rng(6);
  for (int i = 0; i < 100; ++i) {
    VirtualCamera v = random_camera(rng);
    v.beta = 0;
    v.gamma = 0;
    const Eigen::Vector3d p = random_visible_point(v, rng);
    const Eigen::Matrix<double, 2, 3> l = interaction_matrix_eq15(v, p);
    const double h = 1e-4;
    auto xy = [](const VirtualCamera& c, const Eigen::Vector3d& q) -> Eigen::Vector2d {
      return c.ndc_from_world(q).head<2>();
    };
    Eigen::Matrix<double, 2, 3> fd;
    // v_z: the object moves along Z_w.
    fd.col(0) =
        (xy(v, p + h * Eigen::Vector3d::UnitZ()) - xy(v, p - h * Eigen::Vector3d::UnitZ())) /
        (2 * h);
    // dE_x, dE_y: the eye moves along X_w, Y_w.
    for (int axis = 0; axis < 2; ++axis) {
      VirtualCamera plus = v, minus = v;
      plus.eye[axis] += h;
      minus.eye[axis] -= h;
      fd.col(1 + axis) = (xy(plus, p) - xy(minus, p)) / (2 * h);
    }
    EXPECT_LT((l - fd).cwiseAbs().maxCoeff(), 1e-6 * (1 + l.cwiseAbs().maxCoeff())) << i;
    EXPECT_EQ(l(1, 1), 0.0);
  }
}

TEST(VirtualCameraTest, Equation15NeedsBetaAndGammaZero) {
  VirtualCamera v;
  v.alpha = 0.5;
  v.beta = 0.01;
  EXPECT_THROW(interaction_matrix_eq15(v, {0, 0, -10}), Error);
  v.beta = 0;
  v.gamma = -0.01;
  EXPECT_THROW(interaction_matrix_eq15(v, {0, 0, -10}), Error);
}

}  // namespace
}  // namespace loupe
