#include "tracking/gripper_tip.h"

#include <gtest/gtest.h>

namespace loupe::tracking {
namespace {

// Paper 002, §VI.A(3) (seeds/README.md): T' = (0.903677, -26.33871, -1.136224) mm, r = 1.0 mm,
// delta = 3.6 mm give the tip (0.903677, -22.73871, -0.136224) mm.
TEST(GripperTip, ReproducesThePaperNumbers) {
  const Eigen::Vector3d tip = gripper_tip_from_marker({0.903677, -26.33871, -1.136224});
  EXPECT_NEAR(tip.x(), 0.903677, 1e-9);
  EXPECT_NEAR(tip.y(), -22.73871, 1e-9);
  EXPECT_NEAR(tip.z(), -0.136224, 1e-9);
}

TEST(GripperTip, MidpointIgnoresTheApex) {
  const Eigen::Vector3d m = marker_midpoint({1.0, -27.0, -1.0}, {0.8, -25.6, -1.2});
  EXPECT_NEAR(m.x(), 0.9, 1e-12);
  EXPECT_NEAR(m.y(), -26.3, 1e-12);
  EXPECT_NEAR(m.z(), -1.1, 1e-12);
}

TEST(GripperTip, UsesTheGivenGeometry) {
  const Eigen::Vector3d tip = gripper_tip_from_marker({0, 0, 0}, {2.0, 0.5});
  EXPECT_EQ(tip, Eigen::Vector3d(0.0, 2.0, 0.5));
}

}  // namespace
}  // namespace loupe::tracking
