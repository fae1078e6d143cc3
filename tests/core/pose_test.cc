#include "core/pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/units.h"

namespace loupe {
namespace {

TEST(PoseTest, ElementaryRotations) {
  const double a = 0.3, c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d rx, ry, rz;
  rx << 1, 0, 0, 0, c, -s, 0, s, c;
  ry << c, 0, s, 0, 1, 0, -s, 0, c;
  rz << c, -s, 0, s, c, 0, 0, 0, 1;
  EXPECT_LT((rot_x(a) - rx).norm(), 1e-15);
  EXPECT_LT((rot_y(a) - ry).norm(), 1e-15);
  EXPECT_LT((rot_z(a) - rz).norm(), 1e-15);
  EXPECT_LT((rotation_from_euler_zyx(0.1, 0.2, 0.3) - rot_z(0.1) * rot_y(0.2) * rot_x(0.3)).norm(),
            1e-15);
}

TEST(PoseTest, EulerRoundTrip) {
  std::mt19937 gen(1);
  std::uniform_real_distribution<> u(-1, 1);
  for (int i = 0; i < 1000; ++i) {
    const double z = 3.1 * u(gen), y = 1.55 * u(gen), x = 3.1 * u(gen);
    const Eigen::Vector3d zyx = euler_zyx_from_rotation(rotation_from_euler_zyx(z, y, x));
    EXPECT_NEAR(zyx[0], z, 1e-12);
    EXPECT_NEAR(zyx[1], y, 1e-12);
    EXPECT_NEAR(zyx[2], x, 1e-12);
  }
}

TEST(PoseTest, EulerOfAnyRotationReproducesIt) {
  std::mt19937 gen(2);
  std::uniform_real_distribution<> u(-1, 1);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Matrix3d r =
        Eigen::Quaterniond(u(gen), u(gen), u(gen), u(gen)).normalized().toRotationMatrix();
    const Eigen::Vector3d zyx = euler_zyx_from_rotation(r);
    EXPECT_LT((rotation_from_euler_zyx(zyx[0], zyx[1], zyx[2]) - r).norm(), 1e-12);
    EXPECT_LE(std::abs(zyx[1]), kPi / 2);
  }
}

TEST(PoseTest, EulerAtGimbalLock) {
  for (double y : {kPi / 2, -kPi / 2}) {
    for (double z : {-2.0, 0.0, 0.4}) {
      for (double x : {-1.0, 0.0, 0.7}) {
        const Eigen::Matrix3d r = rotation_from_euler_zyx(z, y, x);
        const Eigen::Vector3d zyx = euler_zyx_from_rotation(r);
        EXPECT_NEAR(zyx[1], y, 1e-15);
        EXPECT_EQ(zyx[2], 0.0);  // all of the free angle goes into z
        // Only z - x (y = +90 deg) or z + x (y = -90 deg) is defined.
        const double expected_z = y > 0 ? z - x : z + x;
        EXPECT_NEAR(std::remainder(zyx[0] - expected_z, 2 * kPi), 0.0, 1e-12);
        EXPECT_LT((rotation_from_euler_zyx(zyx[0], zyx[1], zyx[2]) - r).norm(), 1e-12);
      }
    }
  }
}

TEST(PoseTest, EulerNearGimbalLock) {
  for (double eps : {1e-3, 1e-5, 1e-6, 1e-7, 1e-9, 1e-12, 1e-15}) {
    for (double sign : {1.0, -1.0}) {
      const Eigen::Matrix3d r = rotation_from_euler_zyx(0.4, sign * (kPi / 2 - eps), -0.3);
      const Eigen::Vector3d zyx = euler_zyx_from_rotation(r);
      EXPECT_LT((rotation_from_euler_zyx(zyx[0], zyx[1], zyx[2]) - r).norm(), 1e-14)
          << "eps " << eps << " sign " << sign;
      // y itself is well conditioned (asin(-r(2,0)) would lose ~half the digits here).
      EXPECT_NEAR(zyx[1], sign * (kPi / 2 - eps), 1e-15) << "eps " << eps;
    }
  }
}

TEST(PoseTest, MakeIsometryAndRotationAngle) {
  const Eigen::Isometry3d t = make_isometry(rot_z(0.5), {1, 2, 3});
  EXPECT_EQ(t.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_LT((t * Eigen::Vector3d(1, 0, 0) -
             (Eigen::Vector3d(std::cos(0.5), std::sin(0.5), 0) + Eigen::Vector3d(1, 2, 3)))
                .norm(),
            1e-15);
  EXPECT_NEAR(rotation_angle(rot_x(0.25) * rot_y(0.0)), 0.25, 1e-15);
  EXPECT_NEAR(rotation_angle(Eigen::Matrix3d::Identity()), 0.0, 1e-15);
  EXPECT_NEAR(rotation_angle(rot_z(-2.0)), 2.0, 1e-14);
}

}  // namespace
}  // namespace loupe
