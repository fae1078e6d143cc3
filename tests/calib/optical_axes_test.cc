#include "calib/optical_axes.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace loupe::calib {
namespace {

// Paper 000, eq (16) as printed (px per um).
Eigen::Matrix<double, 4, 3> paper_j3() {
  Eigen::Matrix<double, 4, 3> j3;
  j3 << 0.1111, -0.0840, 0.0081,  //
      0.0071, -0.0003, -0.1561,   //
      -0.0952, -0.1248, 0.0018,   //
      -0.0001, 0.0069, -0.1782;
  return j3;
}

Eigen::Matrix<double, 2, 3> paper_j2() {
  Eigen::Matrix<double, 2, 3> j2;
  j2 << -0.3285, -0.3828, -0.0862,  //
      -0.3839, 0.3389, -0.0701;
  return j2;
}

// seeds/README.md: eq (4) on eq (16)'s J3 gives about [23.29, 30.90, 1] (C2) and
// [-33.21, 25.34, 1] (C3), not the V2, V3 printed in eq (17).
TEST(OpticalAxes, NullVectorsOfThePaperJ3) {
  const Eigen::Matrix<double, 4, 3> j3 = paper_j3();
  const Eigen::Vector3d v2 = optical_axis(j3.topRows<2>());
  const Eigen::Vector3d v3 = optical_axis(j3.bottomRows<2>());
  EXPECT_NEAR(v2.x(), 23.29, 0.01);
  EXPECT_NEAR(v2.y(), 30.90, 0.01);
  EXPECT_EQ(v2.z(), 1.0);
  EXPECT_NEAR(v3.x(), -33.21, 0.01);
  EXPECT_NEAR(v3.y(), 25.34, 0.01);
  EXPECT_LT((j3.topRows<2>() * v2).norm(), 1e-12);
  EXPECT_LT((j3.bottomRows<2>() * v3).norm(), 1e-12);
}

// Eq (18) from eq (5) with eq (17)'s V: J2 V2 gives [0.99998, -0.00646], the negative of the
// printed V2' (a view direction holds up to sign; ours keeps V's third component +1), and J2 V3
// gives the printed V3' = [-0.1005, -0.9951] to the printed digits' precision.
TEST(OpticalAxes, ViewDirectionsOfEq18) {
  const Eigen::Vector2d v2p = view_direction(paper_j2(), {-5.0535, -5.5885, 1.0});
  EXPECT_NEAR(v2p.x(), 0.99998, 1e-5);
  EXPECT_NEAR(v2p.y(), -0.00646, 1e-5);
  const Eigen::Vector2d v3p = view_direction(paper_j2(), {4.9828, -3.6540, 1.0});
  EXPECT_NEAR(v3p.x(), -0.1005, 5e-4);
  EXPECT_NEAR(v3p.y(), -0.9951, 5e-4);
}

TEST(OpticalAxes, RefusesParallelRows) {
  Eigen::Matrix<double, 2, 3> rows;
  rows << 1, 2, 3, 2, 4, 6;
  EXPECT_THROW(optical_axis(rows), Error);
}

}  // namespace
}  // namespace loupe::calib
