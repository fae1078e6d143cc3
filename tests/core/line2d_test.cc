#include "core/line2d.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <cmath>
#include <random>

#include "core/error.h"
#include "core/units.h"

namespace loupe {
namespace {

using ::testing::HasSubstr;

TEST(Line2dTest, FromCoefficientsNormalises) {
  const Line2d l = Line2d::from_coefficients(3, 4, 10);
  EXPECT_DOUBLE_EQ(l.a, 0.6);
  EXPECT_DOUBLE_EQ(l.b, 0.8);
  EXPECT_DOUBLE_EQ(l.c, 2.0);
  const Line2d m = Line2d::from_coefficients(-3, -4, -10);  // same points, opposite orientation
  EXPECT_DOUBLE_EQ(m.a, -0.6);
  EXPECT_THROW(Line2d::from_coefficients(0, 0, 1), Error);
  EXPECT_THROW(Line2d::from_coefficients(NAN, 1, 1), Error);
}

TEST(Line2dTest, ThroughPoints) {
  // Horizontal line v = 2, directed towards +u.
  const Line2d h = Line2d::through_points({1, 2}, {5, 2});
  EXPECT_DOUBLE_EQ(h.a, 0.0);
  EXPECT_DOUBLE_EQ(h.b, 1.0);
  EXPECT_DOUBLE_EQ(h.c, -2.0);
  EXPECT_DOUBLE_EQ(h.angle(), 0.0);
  // Diagonal through (0,0) and (3,4).
  const Line2d d = Line2d::through_points({0, 0}, {3, 4});
  EXPECT_DOUBLE_EQ(d.a, -0.8);
  EXPECT_DOUBLE_EQ(d.b, 0.6);
  EXPECT_DOUBLE_EQ(d.c, 0.0);
  EXPECT_NEAR(d.signed_distance({3, 4}), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(d.angle(), std::atan2(4.0, 3.0));
  EXPECT_DOUBLE_EQ(std::hypot(d.a, d.b), 1.0);
  // Both endpoints lie on the line far from the origin too.
  const Line2d f = Line2d::through_points({1000.25, -2000.5}, {1003.5, -1990.0});
  EXPECT_NEAR(f.signed_distance({1000.25, -2000.5}), 0.0, 1e-12);
  EXPECT_NEAR(f.signed_distance({1003.5, -1990.0}), 0.0, 1e-12);
}

TEST(Line2dTest, ThroughPointsRejectsCoincidentPoints) {
  try {
    Line2d::through_points({1, 2}, {1, 2});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("coincide"));
  }
}

TEST(Line2dTest, AngleRangeAndOrientation) {
  // Direction (B, -A): angle of q - p, in (-pi, pi], positive towards +v.
  EXPECT_DOUBLE_EQ(Line2d::through_points({0, 0}, {0, 1}).angle(), kPi / 2);    // down the image
  EXPECT_DOUBLE_EQ(Line2d::through_points({0, 0}, {0, -1}).angle(), -kPi / 2);  // up the image
  EXPECT_DOUBLE_EQ(Line2d::through_points({0, 0}, {-1, 0}).angle(), kPi);
  EXPECT_DOUBLE_EQ(Line2d::through_points({0, 0}, {-1, -1}).angle(), -3 * kPi / 4);
  const Line2d l = Line2d::through_points({0, 0}, {1, 1});
  EXPECT_DOUBLE_EQ(l.angle(), kPi / 4);
  EXPECT_DOUBLE_EQ(l.flipped().angle(), -3 * kPi / 4);
  EXPECT_EQ(l.direction(), Eigen::Vector2d(l.b, -l.a));
}

TEST(Line2dTest, SignedDistanceAndProjection) {
  const Line2d h = Line2d::through_points({0, 2}, {1, 2});  // v = 2, directed towards +u
  // Normal (0, 1): positive below the line on the screen (v down), i.e. to the right of travel.
  EXPECT_DOUBLE_EQ(h.signed_distance({7, 5}), 3.0);
  EXPECT_DOUBLE_EQ(h.signed_distance({7, -1}), -3.0);
  EXPECT_DOUBLE_EQ(h.flipped().signed_distance({7, 5}), -3.0);
  EXPECT_EQ(h.project({7, 5}), Eigen::Vector2d(7, 2));
  // Projection onto u + v = 2 (diagonal).
  const Line2d d = Line2d::from_coefficients(1, 1, -2);
  const Eigen::Vector2d foot = d.project({3, 3});
  EXPECT_NEAR(foot.x(), 1.0, 1e-15);
  EXPECT_NEAR(foot.y(), 1.0, 1e-15);
  EXPECT_NEAR(d.signed_distance({3, 3}), 4 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(d.signed_distance(foot), 0.0, 1e-15);
  // A point on the line projects to itself.
  EXPECT_LT((d.project({5, -3}) - Eigen::Vector2d(5, -3)).norm(), 1e-15);
}

TEST(Line2dTest, IntersectionExactValues) {
  // u = 3 and v = -2.
  const Line2d vertical = Line2d::from_coefficients(1, 0, -3);
  const Line2d horizontal = Line2d::from_coefficients(0, 1, 2);
  const auto p = intersection(vertical, horizontal);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(*p, Eigen::Vector2d(3, -2));
  // v = u and v = -u + 4 meet at (2, 2).
  const auto q =
      intersection(Line2d::through_points({0, 0}, {1, 1}), Line2d::through_points({0, 4}, {4, 0}));
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR(q->x(), 2.0, 1e-14);
  EXPECT_NEAR(q->y(), 2.0, 1e-14);
  // Order of the lines and their orientation do not matter.
  const auto r = intersection(Line2d::through_points({4, 0}, {0, 4}),
                              Line2d::through_points({1, 1}, {0, 0}).flipped());
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR((*r - *q).norm(), 0.0, 1e-14);
}

TEST(Line2dTest, IntersectionFormulaMatchesCramer) {
  // Unnormalised coefficients, as in paper 000 eq (9): u = (B1C2 - B2C1)/(A1B2 - A2B1),
  // v = (A2C1 - A1C2)/(A1B2 - A2B1). 2u + 3v - 13 = 0 and u - v + 1 = 0 meet at (2, 3).
  const auto p =
      intersection(Line2d::from_coefficients(2, 3, -13), Line2d::from_coefficients(1, -1, 1));
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x(), 2.0, 1e-14);
  EXPECT_NEAR(p->y(), 3.0, 1e-14);
  std::mt19937 gen(7);
  std::uniform_real_distribution<> u(-100, 100);
  for (int i = 0; i < 100; ++i) {
    const Line2d l1 = Line2d::from_coefficients(u(gen), u(gen), u(gen));
    const Line2d l2 = Line2d::from_coefficients(u(gen), u(gen), u(gen));
    const auto x = intersection(l1, l2);
    ASSERT_TRUE(x.has_value());
    const double scale = 1 + x->norm();
    EXPECT_NEAR(l1.signed_distance(*x), 0.0, 1e-12 * scale);
    EXPECT_NEAR(l2.signed_distance(*x), 0.0, 1e-12 * scale);
  }
}

TEST(Line2dTest, IntersectionOfParallelLinesIsEmpty) {
  const Line2d a = Line2d::through_points({0, 0}, {1, 2});
  const Line2d b = Line2d::through_points({5, 0}, {6, 2});
  EXPECT_FALSE(intersection(a, b).has_value());
  EXPECT_FALSE(intersection(a, a).has_value());
  EXPECT_FALSE(intersection(a, a.flipped()).has_value());
  // Nearly parallel within a chosen tolerance.
  const Line2d c = Line2d::from_coefficients(std::sin(1e-6), std::cos(1e-6), 0);
  const Line2d d = Line2d::from_coefficients(0, 1, -1);
  EXPECT_TRUE(intersection(c, d).has_value());
  EXPECT_FALSE(intersection(c, d, 1e-5).has_value());
}

TEST(Line2dTest, TotalLeastSquaresExactLine) {
  // Points exactly on v = 0.5 u + 3: the fit reproduces the line.
  std::vector<Eigen::Vector2d> pts;
  for (int i = -5; i <= 5; ++i) pts.emplace_back(i, 0.5 * i + 3);
  const Line2d l = Line2d::fit_total_least_squares(pts);
  const Line2d expected = Line2d::through_points({0, 3}, {2, 4});
  EXPECT_NEAR(l.a, expected.a, 1e-14);
  EXPECT_NEAR(l.b, expected.b, 1e-14);
  EXPECT_NEAR(l.c, expected.c, 1e-13);
  for (const auto& p : pts) EXPECT_NEAR(l.signed_distance(p), 0.0, 1e-13);
}

TEST(Line2dTest, TotalLeastSquaresIsOrthogonalRegression) {
  // Symmetric offsets: (0, +-1), (10, +-1) fit v = 0 (ordinary and orthogonal regression agree);
  // a vertical cloud is fitted as a vertical line, which ordinary regression v(u) cannot do.
  const Line2d h = Line2d::fit_total_least_squares({{0, 1}, {0, -1}, {10, 1}, {10, -1}});
  EXPECT_NEAR(h.a, 0.0, 1e-15);
  EXPECT_NEAR(h.b, 1.0, 1e-15);
  EXPECT_NEAR(h.c, 0.0, 1e-15);
  const Line2d v = Line2d::fit_total_least_squares({{7, 0}, {7, 1}, {7, 2}, {7.0, 30}});
  // Vertical: angle() canonicalised to +pi/2 (direction +v).
  EXPECT_NEAR(v.a, -1.0, 1e-15);
  EXPECT_NEAR(v.b, 0.0, 1e-15);
  EXPECT_NEAR(v.c, 7.0, 1e-13);
  EXPECT_NEAR(v.angle(), kPi / 2, 1e-15);
  // Orthogonal distances: points (0,0), (1,1), (2,2) and (1,1) +- (1,-1)/sqrt(2)*0.1 on both
  // sides keep the diagonal.
  const double e = 0.1 / std::sqrt(2.0);
  const Line2d d =
      Line2d::fit_total_least_squares({{0, 0}, {1 + e, 1 - e}, {1 - e, 1 + e}, {2, 2}});
  EXPECT_NEAR(d.angle(), kPi / 4, 1e-14);
  EXPECT_NEAR(d.signed_distance({5, 5}), 0.0, 1e-13);
}

TEST(Line2dTest, TotalLeastSquaresWeights) {
  // Two parallel clusters v = 0 and v = 1 with weights 3 : 1 give v = 0.25.
  std::vector<Eigen::Vector2d> pts = {{0, 0}, {10, 0}, {0, 1}, {10, 1}};
  const Line2d l = Line2d::fit_total_least_squares(pts, {3, 3, 1, 1});
  EXPECT_NEAR(l.a, 0.0, 1e-15);
  EXPECT_NEAR(l.b, 1.0, 1e-15);
  EXPECT_NEAR(l.c, -0.25, 1e-15);
  // A zero weight removes an outlier completely.
  pts = {{0, 0}, {1, 1}, {2, 2}, {1, 50}};
  const Line2d m = Line2d::fit_total_least_squares(pts, {1, 1, 1, 0});
  EXPECT_NEAR(m.angle(), kPi / 4, 1e-14);
  EXPECT_NEAR(m.c, 0.0, 1e-14);
}

TEST(Line2dTest, TotalLeastSquaresOrientationRange) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<> u(-kPi, kPi);
  std::normal_distribution<> noise(0.0, 0.01);
  for (int i = 0; i < 50; ++i) {
    const double theta = u(gen);
    const Eigen::Vector2d dir(std::cos(theta), std::sin(theta));
    std::vector<Eigen::Vector2d> pts;
    for (int k = 0; k < 30; ++k)
      pts.push_back(Eigen::Vector2d(300, 200) + (k - 15) * dir +
                    noise(gen) * Eigen::Vector2d(-dir.y(), dir.x()));
    const Line2d l = Line2d::fit_total_least_squares(pts);
    EXPECT_GT(l.angle(), -kPi / 2);
    EXPECT_LE(l.angle(), kPi / 2);
    EXPECT_NEAR(std::hypot(l.a, l.b), 1.0, 1e-15);
    // Same line as theta up to the half-turn ambiguity.
    EXPECT_NEAR(std::abs(std::sin(l.angle() - theta)), 0.0, 5e-3);
  }
}

TEST(Line2dTest, TotalLeastSquaresDegenerateInputs) {
  EXPECT_THROW(Line2d::fit_total_least_squares({}), Error);
  EXPECT_THROW(Line2d::fit_total_least_squares({{1, 2}}), Error);
  try {
    Line2d::fit_total_least_squares({{1, 2}, {1, 2}, {1, 2}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("coincide"));
  }
  // Corners of a square: no preferred direction.
  try {
    Line2d::fit_total_least_squares({{0, 0}, {1, 0}, {1, 1}, {0, 1}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no preferred direction"));
  }
  // Weights: wrong count, negative, or only one point with positive weight.
  EXPECT_THROW(Line2d::fit_total_least_squares({{0, 0}, {1, 1}}, {1}), Error);
  EXPECT_THROW(Line2d::fit_total_least_squares({{0, 0}, {1, 1}}, {1, -1}), Error);
  EXPECT_THROW(Line2d::fit_total_least_squares({{0, 0}, {1, 1}, {2, 2}}, {1, 0, 0}), Error);
  // Two distinct points are enough.
  const Line2d two = Line2d::fit_total_least_squares({{0, 0}, {2, 0}});
  EXPECT_NEAR(two.b, 1.0, 1e-15);
  EXPECT_NEAR(two.c, 0.0, 1e-15);
}

TEST(Line2dTest, ViewFrameOfEquation13) {
  // V' = (1, 0): the identity.
  EXPECT_EQ(view_frame_from_image({1, 0}, {3, 4}), Eigen::Vector2d(3, 4));
  // V' = (0, 1) (camera i looks along +v of camera 1): u_bar = v, v_bar = -u.
  EXPECT_EQ(view_frame_from_image({0, 1}, {3, 4}), Eigen::Vector2d(4, -3));
  // The printed matrix [du dv; -dv du] with a unit direction (0.6, 0.8).
  const Eigen::Vector2d p = view_frame_from_image({0.6, 0.8}, {10, 5});
  EXPECT_NEAR(p.x(), 0.6 * 10 + 0.8 * 5, 1e-14);
  EXPECT_NEAR(p.y(), -0.8 * 10 + 0.6 * 5, 1e-14);
  // The direction is normalised: (3, 4) is the same as (0.6, 0.8).
  EXPECT_LT((view_frame_from_image({3, 4}, {10, 5}) - p).norm(), 1e-14);
  // The view direction itself becomes the first axis; lengths are kept.
  const Eigen::Vector2d dir(0.6, 0.8);
  EXPECT_LT((view_frame_from_image(dir, 7 * dir) - Eigen::Vector2d(7, 0)).norm(), 1e-14);
  EXPECT_NEAR(view_frame_rotation({0.2, -0.9}).determinant(), 1.0, 1e-15);
  // Inverse.
  EXPECT_LT((image_from_view_frame({3, 4}, p) - Eigen::Vector2d(10, 5)).norm(), 1e-14);
  // The paper's V2' (000, eq 18 up to sign): v_bar orders points across the view direction.
  const Eigen::Vector2d v2(0.99998, -0.00646);
  const Eigen::Vector2d left = view_frame_from_image(v2, {100, 50});
  const Eigen::Vector2d right = view_frame_from_image(v2, {100, 60});
  EXPECT_GT(right.y(), left.y());
  EXPECT_THROW(view_frame_rotation({0, 0}), Error);
  EXPECT_THROW(view_frame_rotation({NAN, 1}), Error);
}

}  // namespace
}  // namespace loupe
