#include "core/pinhole_camera.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

namespace loupe {
namespace {

// Distortion within what calibrated microscope and machine-vision lenses give.
PinholeIntrinsics random_intrinsics(std::mt19937& gen, bool with_skew) {
  std::uniform_real_distribution<> u(0, 1);
  auto in = [&](double lo, double hi) { return lo + (hi - lo) * u(gen); };
  PinholeIntrinsics k;
  k.fx = in(800, 20000);
  k.fy = k.fx * in(0.95, 1.05);
  k.s = with_skew ? in(-5, 5) : 0.0;
  k.cx = in(500, 1500);
  k.cy = in(400, 1200);
  k.distortion = {in(-0.3, 0.3), in(-0.5, 0.5), in(-2e-3, 2e-3), in(-2e-3, 2e-3), in(-0.5, 0.5)};
  return k;
}

Eigen::Vector3d random_point_in_view(std::mt19937& gen) {
  std::uniform_real_distribution<> u(-1, 1);
  const double z = 50 + 100 * (u(gen) + 1);
  // Normalised coordinates up to +-0.4 (a ~44 deg field): the realistic domain of such lenses.
  return {0.4 * u(gen) * z, 0.4 * u(gen) * z, z};
}

TEST(PinholeCameraTest, ProjectAgreesWithOpenCv) {
  std::mt19937 gen(1);
  for (int c = 0; c < 50; ++c) {
    const PinholeIntrinsics k = random_intrinsics(gen, /*with_skew=*/false);
    std::vector<cv::Point3d> object;
    std::vector<Eigen::Vector3d> points;
    for (int i = 0; i < 200; ++i) {
      points.push_back(random_point_in_view(gen));
      object.emplace_back(points.back().x(), points.back().y(), points.back().z());
    }
    const cv::Matx33d camera_matrix(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    const std::vector<double> dist(k.distortion.begin(), k.distortion.end());
    std::vector<cv::Point2d> image;
    cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera_matrix, dist, image);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector2d p = k.project(points[i]);
      EXPECT_NEAR(p.x(), image[i].x, 1e-9) << "camera " << c << " point " << i;
      EXPECT_NEAR(p.y(), image[i].y, 1e-9) << "camera " << c << " point " << i;
    }
  }
}

TEST(PinholeCameraTest, ProjectWithSkewFollowsHeaderFormula) {
  std::mt19937 gen(2);
  for (int c = 0; c < 20; ++c) {
    const PinholeIntrinsics k = random_intrinsics(gen, /*with_skew=*/true);
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d p = random_point_in_view(gen);
      const double x = p.x() / p.z(), y = p.y() / p.z();
      const auto& [k1, k2, p1, p2, k3] = k.distortion;
      const double r2 = x * x + y * y;
      const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
      const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
      const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
      const Eigen::Vector2d got = k.project(p);
      EXPECT_NEAR(got.x(), k.fx * xd + k.s * yd + k.cx, 1e-9);
      EXPECT_NEAR(got.y(), k.fy * yd + k.cy, 1e-9);
    }
  }
  // Exact values without distortion: u = fx x + s y + cx.
  PinholeIntrinsics k;
  k.fx = 100;
  k.fy = 200;
  k.s = 3;
  k.cx = 10;
  k.cy = 20;
  const Eigen::Vector2d p = k.project({1, 2, 4});
  EXPECT_DOUBLE_EQ(p.x(), 100 * 0.25 + 3 * 0.5 + 10);
  EXPECT_DOUBLE_EQ(p.y(), 200 * 0.5 + 20);
}

TEST(PinholeCameraTest, UnprojectGivesTheRayThroughThePoint) {
  std::mt19937 gen(3);
  for (int c = 0; c < 40; ++c) {
    const PinholeIntrinsics k = random_intrinsics(gen, /*with_skew=*/c % 2 == 1);
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d p = random_point_in_view(gen);
      const Eigen::Vector3d ray = k.unproject(k.project(p));
      EXPECT_NEAR(ray.norm(), 1.0, 1e-14);
      EXPECT_GT(ray.z(), 0.0);
      // Distance of p from the ray, relative to its depth (= angle), to 1e-9 ...
      EXPECT_LT(ray.cross(p.normalized()).norm(), 1e-9);
      // ... and the reprojection to 1e-9 px.
      EXPECT_LT((k.project(ray) - k.project(p)).norm(), 1e-9);
    }
  }
}

TEST(PinholeCameraTest, KRoundTripAndBehindCamera) {
  Eigen::Matrix3d K;
  K << 1000, 2, 320, 0, 1100, 240, 0, 0, 1;
  const PinholeIntrinsics k = PinholeIntrinsics::from_K(K, {0.1, 0, 0, 0, 0});
  EXPECT_EQ(k.K(), K);
  EXPECT_TRUE(k.has_distortion());
  EXPECT_FALSE(PinholeIntrinsics::from_K(K).has_distortion());
  EXPECT_TRUE(std::isnan(k.project({0, 0, 0}).x()));
  EXPECT_TRUE(std::isnan(k.project({1, 1, -5}).y()));
  // The principal point unprojects to the optical axis.
  EXPECT_LT((k.unproject({320, 240}) - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
}

}  // namespace
}  // namespace loupe
