// Interaction matrices of the registration servo against finite differences of the projection,
// and the reduction of the general 6-DOF form to paper 002's eq (15).
#include "tracking/interaction_matrix.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/pose.h"

namespace loupe::tracking {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Camera distorted_pinhole() {
  Camera c;
  c.name = "test";
  c.width = 2448;
  c.height = 2050;
  PinholeIntrinsics k;
  k.fx = 15000;
  k.fy = 15010;
  k.s = 3.0;
  k.cx = 1231.7;
  k.cy = 1018.2;
  k.distortion = {-0.08, 0.6, 0.0002, -0.0001, 0.01};
  c.intrinsics = k;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation_from_euler_zyx(0.1, -0.2, 0.7);
  t.translation() = Eigen::Vector3d(0.3, -0.5, 60.0) - t.linear() * Eigen::Vector3d(0.2, 0.1, -0.3);
  c.cam_from_world = t;
  return c;
}

Camera telecentric() {
  Camera c = distorted_pinhole();
  c.intrinsics = TelecentricIntrinsics{250.0, 251.0, 1224.0, 1025.0};
  return c;
}

// d f(apply_twist(pose, h e_i)) / dh by central differences, for each of the 6 twist components.
template <typename F>
Eigen::MatrixXd numeric_twist_jacobian(F f, const Eigen::Isometry3d& pose, const Eigen::Vector3d& centre) {
  const double h = 1e-6;
  const Eigen::VectorXd f0 = f(pose);
  Eigen::MatrixXd j(f0.size(), 6);
  for (int i = 0; i < 6; ++i) {
    Vector6d d = Vector6d::Zero();
    d(i) = h;
    j.col(i) = (f(apply_twist(pose, d, centre)) - f(apply_twist(pose, -d, centre))) / (2 * h);
  }
  return j;
}

Eigen::Isometry3d some_pose() {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = rotation_from_euler_zyx(0.3, 0.1, -0.2);
  p.translation() = Eigen::Vector3d(0.1, -0.2, 0.05);
  return p;
}

TEST(InteractionMatrix, PointMatchesFiniteDifferencesThroughDistortionAndSkew) {
  for (const Camera& cam : {distorted_pinhole(), telecentric()}) {
    const Eigen::Isometry3d pose = some_pose();
    const Eigen::Vector3d centre(0.4, 0.2, -0.1);
    for (const Eigen::Vector3d& pm : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.2, -0.8, 0.5),
                                      Eigen::Vector3d(-2.0, 1.5, -1.0)}) {
      const Eigen::MatrixXd numeric = numeric_twist_jacobian(
          [&](const Eigen::Isometry3d& p) -> Eigen::VectorXd { return cam.project(p * pm); }, pose, centre);
      const Matrix26 analytic = point_interaction_matrix(cam, pose * pm, centre);
      EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-4 * analytic.cwiseAbs().maxCoeff())
          << cam.name << " point " << pm.transpose() << "\nanalytic\n" << analytic << "\nnumeric\n" << numeric;
    }
  }
}

TEST(InteractionMatrix, PointToLineMatchesFiniteDifferences) {
  const Camera cam = distorted_pinhole();
  const Eigen::Isometry3d pose = some_pose();
  const Eigen::Vector3d centre = pose.translation();
  const Eigen::Vector2d n = Eigen::Vector2d(0.6, -0.8);
  const double c = -100.0;
  const Eigen::Vector3d pm(0.7, 0.3, -0.4);
  const Eigen::MatrixXd numeric = numeric_twist_jacobian(
      [&](const Eigen::Isometry3d& p) -> Eigen::VectorXd {
        Eigen::VectorXd d(1);
        d(0) = n.dot(cam.project(p * pm)) + c;
        return d;
      },
      pose, centre);
  const Matrix16 analytic = point_to_line_interaction_matrix(cam, pose * pm, centre, n);
  EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-4 * analytic.cwiseAbs().maxCoeff());
  // It is n^T of the point's interaction matrix.
  EXPECT_LT((analytic - n.transpose() * point_interaction_matrix(cam, pose * pm, centre)).norm(), 1e-9);
}

VirtualCamera paper_camera(double beta, double gamma) {
  VirtualCamera v;
  v.eye = {-0.4518385, -27.0, 6.0};
  v.alpha = 45 * kDeg;
  v.beta = beta;
  v.gamma = gamma;
  v.vfov = 2 * std::atan(2050.0 / (2 * 15010.0));
  v.aspect = 2448.0 / 2050.0;
  v.near_mm = 20;
  v.far_mm = 200;
  v.l_w = 0;
  v.r_w = 2448;
  v.b_w = 0;
  v.t_w = 2050;
  v.width = 2448;
  v.height = 2050;
  return v;
}

Eigen::VectorXd ndc(const VirtualCamera& v, const Eigen::Vector3d& x) { return v.ndc_from_world(x).head<2>(); }

TEST(InteractionMatrix, NdcMatchesFiniteDifferencesForAnyEulerAngles) {
  const VirtualCamera v = paper_camera(4 * kDeg, -7 * kDeg);
  const Eigen::Isometry3d pose = Eigen::Translation3d(0.2, -20.0, 0.1) * Eigen::Isometry3d::Identity();
  const Eigen::Vector3d centre = pose.translation();
  const Eigen::Vector3d pm(0.5, 0.2, -0.3);
  const Eigen::MatrixXd numeric_object = numeric_twist_jacobian(
      [&](const Eigen::Isometry3d& p) -> Eigen::VectorXd { return ndc(v, p * pm); }, pose, centre);
  const Eigen::Matrix<double, 2, 9> analytic = ndc_interaction_matrix(v, pose * pm, centre);
  const double scale = analytic.cwiseAbs().maxCoeff();
  EXPECT_LT((analytic.leftCols<6>() - numeric_object).cwiseAbs().maxCoeff(), 1e-5 * scale);
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    VirtualCamera plus = v, minus = v;
    plus.eye(i) += h;
    minus.eye(i) -= h;
    const Eigen::Vector2d d = (ndc(plus, pose * pm) - ndc(minus, pose * pm)) / (2 * h);
    EXPECT_LT((analytic.col(6 + i) - d).cwiseAbs().maxCoeff(), 1e-5 * scale) << "eye axis " << i;
  }
}

TEST(InteractionMatrix, ReducesToEq15ForThePapersCase) {
  const VirtualCamera v = paper_camera(0.0, 0.0);
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(0, -20, 0.04419), Eigen::Vector3d(-1, -20, 0.04419),
                                   Eigen::Vector3d(1.0, -20.0, 0.5), Eigen::Vector3d(0.3, -18.0, -1.0)}) {
    const Eigen::Matrix<double, 2, 9> general = ndc_interaction_matrix(v, x, Eigen::Vector3d(0, -15, 0));
    Eigen::Matrix<double, 2, 3> reduced;
    reduced << general.col(2), general.col(6), general.col(7);  // v_z, dE_x, dE_y
    const Eigen::Matrix<double, 2, 3> eq15 = interaction_matrix_eq15(v, x);
    EXPECT_LT((reduced - eq15).cwiseAbs().maxCoeff(), 1e-12 * eq15.cwiseAbs().maxCoeff())
        << "general\n" << reduced << "\neq (15)\n" << eq15;
    // eq (15)'s zero: the eye's X motion does not move y_n.
    EXPECT_NEAR(general(1, 6), 0.0, 1e-15);
  }
}

TEST(InteractionMatrix, PixelFormIsTheNdcFormThroughTheViewport) {
  // The pixel interaction matrix of to_pinhole() is the NDC one scaled by the viewport (eq 2) and
  // the window's y flip: du = (r - l)/2 dx_n, dv = -(t - b)/2 dy_n.
  const VirtualCamera v = paper_camera(2 * kDeg, 3 * kDeg);
  const PinholeView pv = v.to_pinhole();
  Camera cam;
  cam.name = "virtual";
  cam.width = v.width;
  cam.height = v.height;
  cam.intrinsics = pv.intrinsics;
  cam.cam_from_world = pv.cam_from_world;
  const Eigen::Vector3d x(0.2, -19.5, 0.3), c(0, -20, 0);
  const Eigen::Matrix<double, 2, 6> from_ndc =
      Eigen::Vector2d((v.r_w - v.l_w) / 2, -(v.t_w - v.b_w) / 2).asDiagonal() *
      ndc_interaction_matrix(v, x, c).leftCols<6>();
  const Matrix26 pixel = point_interaction_matrix(cam, x, c);
  EXPECT_LT((pixel - from_ndc).cwiseAbs().maxCoeff(), 1e-9 * pixel.cwiseAbs().maxCoeff());
}

TEST(InteractionMatrix, ApplyTwistMovesPointsAsTheTwistSays) {
  const Eigen::Isometry3d pose = some_pose();
  const Eigen::Vector3d c(1, 2, 3), pm(0.5, -0.5, 0.2);
  Vector6d t;
  t << 0.01, -0.02, 0.03, 0.0, 0.0, std::numbers::pi / 2;
  const Eigen::Vector3d x = pose * pm;
  const Eigen::Vector3d expected = c + Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()) * (x - c) +
                                   t.head<3>();
  EXPECT_LT((apply_twist(pose, t, c) * pm - expected).norm(), 1e-12);
}

TEST(InteractionMatrix, PointBehindThePinholeIsAnError) {
  const Camera cam = distorted_pinhole();
  const Eigen::Vector3d behind = cam.cam_from_world.inverse() * Eigen::Vector3d(0, 0, -5);
  EXPECT_THROW(point_interaction_matrix(cam, behind, Eigen::Vector3d::Zero()), Error);
  try {
    pixel_jacobian(cam, Eigen::Vector3d(0, 0, -1));
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("behind camera test"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace loupe::tracking
