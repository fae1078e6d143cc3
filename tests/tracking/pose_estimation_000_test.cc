#include "tracking/pose_estimation_000.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.h"
#include "core/units.h"

namespace loupe::tracking {
namespace {

// A synthetic top view (C1) of paper 000's parts in the models' dimensions (assets/models/README.md):
// u = cu + s x, v = cv - s y (C1 looks down, so the world's Y points up the screen).
constexpr double kS = 435.0;  // px/mm
const Eigen::Vector2d kCentre(1224.0, 1025.0);
constexpr double kLeverFace = 1.469694;   // mm from the axis
constexpr double kGrooveBottom = 1.479694;
constexpr double kHalfLever = 0.3, kHalfGroove = 0.31;

Eigen::Vector2d img(const Eigen::Vector2d& xy, const Eigen::Vector2d& shift_px = Eigen::Vector2d::Zero()) {
  return kCentre + Eigen::Vector2d(kS * xy.x(), -kS * xy.y()) + shift_px;
}
Eigen::Vector2d dir(double a) { return {std::cos(a), std::sin(a)}; }

// B's levers turned by `turn` (counter-clockwise seen from +Z), its image shifted by shift_px.
std::vector<LeverLines> b_levers(double turn, const Eigen::Vector2d& shift_px) {
  std::vector<LeverLines> out;
  for (int r = 0; r < 3; ++r) {
    const double a = deg_to_rad(120.0 * r) + turn;
    const Eigen::Vector2d e = dir(a), t = dir(a + kPi / 2);
    const Eigen::Vector2d p = kLeverFace * e + kHalfLever * t, q = kLeverFace * e - kHalfLever * t;
    out.push_back({Line2d::through_points(img(q, shift_px), img(p, shift_px)),
                   Line2d::through_points(img(p - e, shift_px), img(p, shift_px)),
                   Line2d::through_points(img(q, shift_px), img(q - e, shift_px))});
  }
  return out;
}

std::vector<Line2d> groove_lines() {
  std::vector<Line2d> out;
  for (int r = 0; r < 3; ++r) {
    const Eigen::Vector2d e = dir(deg_to_rad(120.0 * r)), t = dir(deg_to_rad(120.0 * r) + kPi / 2);
    out.push_back(Line2d::through_points(img(kGrooveBottom * e - t), img(kGrooveBottom * e + t)));
  }
  return out;
}

// R: A's top face (outer radius 2, bore 0.6, grooves 0.62 wide to the groove bottom) in C1.
cv::Mat a_region() {
  cv::Mat m = cv::Mat::zeros(2050, 2448, CV_8UC1);
  auto pt = [](const Eigen::Vector2d& xy) { const Eigen::Vector2d p = img(xy); return cv::Point(std::lround(p.x() * 16), std::lround(p.y() * 16)); };
  cv::circle(m, pt({0, 0}), static_cast<int>(std::lround(2.0 * kS * 16)), 255, cv::FILLED, cv::LINE_8, 4);
  cv::circle(m, pt({0, 0}), static_cast<int>(std::lround(0.6 * kS * 16)), 0, cv::FILLED, cv::LINE_8, 4);
  for (int r = 0; r < 3; ++r) {
    const Eigen::Vector2d e = dir(deg_to_rad(120.0 * r)), t = dir(deg_to_rad(120.0 * r) + kPi / 2);
    std::vector<cv::Point> poly = {pt(0.2 * e + kHalfGroove * t), pt(kGrooveBottom * e + kHalfGroove * t),
                                   pt(kGrooveBottom * e - kHalfGroove * t), pt(0.2 * e - kHalfGroove * t)};
    cv::fillConvexPoly(m, poly, 0, cv::LINE_8, 4);
  }
  return m;
}

// ---- coarse orientation (eqs 7, 8) ----

TEST(CoarseOrientation, MeanAngleDifferenceIsWrappedModuloPi) {
  const Line2d a1 = Line2d::through_points({0, 0}, {0, 100});       // vertical, angle +90 deg
  const Line2d b1 = Line2d::through_points({0, 100}, {1.745, 0});   // the other way, ~1 deg off
  const double d = mean_line_angle_difference({b1}, {a1}, "test");
  // b runs the other way; as unoriented lines it is a turned 1 deg towards +v (angle 91 deg).
  EXPECT_NEAR(rad_to_deg(d), rad_to_deg(std::atan2(1.745, 100.0)), 1e-9);
  EXPECT_THROW(mean_line_angle_difference({b1}, {}, "test"), Error);
  EXPECT_THROW(mean_line_angle_difference({}, {}, "test"), Error);
}

// The median leaves one lever far off out: three levers 0.02, 0.03 and 0.25 deg off (the last
// one over A's top face) give 0.03 where the mean says 0.1; two give their mean.
TEST(CoarseOrientation, MedianOverTheLeversIgnoresOneFarOff) {
  const Line2d a = Line2d::through_points({0, 0}, {100, 0});
  auto turned = [](double deg) { return Line2d::through_points({0, 0}, {100, 100 * std::tan(deg_to_rad(deg))}); };
  const std::vector<Line2d> b = {turned(0.02), turned(0.25), turned(0.03)};
  EXPECT_NEAR(rad_to_deg(median_line_angle_difference(b, {a, a, a}, "test")), 0.03, 1e-9);
  EXPECT_NEAR(rad_to_deg(mean_line_angle_difference(b, {a, a, a}, "test")), 0.1, 1e-9);
  EXPECT_NEAR(rad_to_deg(median_line_angle_difference({b[0], b[1]}, {a, a}, "test")), 0.135, 1e-9);
  EXPECT_THROW(median_line_angle_difference(b, {a}, "test"), Error);
  CoarseOrientationLines lines;
  lines.c1_b = b;
  lines.c1_a = {a, a, a};
  lines.c2_b = lines.c2_a = lines.c3_b = lines.c3_a = {a, a};
  lines.c1_median = true;
  EXPECT_NEAR(rad_to_deg(coarse_orientation(lines, Eigen::Matrix3d::Identity()).image_error_rad(0)), 0.03, 1e-9);
}

TEST(CoarseOrientation, RecoversAKnownRotationThroughJ1) {
  // Paper 000's J1 (eq 16); B's lines differ from A's by J1 * rotation in each camera.
  Eigen::Matrix3d j1;
  j1 << 0.0324, -0.0041, -1.1248, 1.2243, 0.0106, -0.0214, 0.1436, -0.8846, 0.1359;
  const Eigen::Vector3d rotation(deg_to_rad(0.4), deg_to_rad(-0.25), deg_to_rad(1.2));
  const Eigen::Vector3d image = j1 * rotation;
  CoarseOrientationLines lines;
  const std::vector<Line2d> a_c1 = groove_lines();
  for (const Line2d& l : a_c1) {
    lines.c1_a.push_back(l);
    // Turn the line about its foot point by image(0); the angle grows towards +v.
    const Eigen::Vector2d f = l.project(kCentre);
    const double ang = l.angle() + image(0);
    lines.c1_b.push_back(Line2d::through_points(f, f + 100.0 * dir(ang)));
  }
  auto side = [](double u0, double delta) {
    const double ang = deg_to_rad(90.0) + delta;
    return Line2d::through_points({u0, 500}, Eigen::Vector2d(u0, 500) + 300.0 * dir(ang));
  };
  lines.c2_a = {side(400, 0), side(2000, 0)};
  lines.c2_b = {side(700, image(1)).flipped(), side(1800, image(1))};
  lines.c3_a = {side(420, 0), side(2010, 0)};
  lines.c3_b = {side(720, image(2)), side(1810, image(2)).flipped()};
  const CoarseOrientation co = coarse_orientation(lines, j1);
  EXPECT_LT((co.image_error_rad - image).norm(), 1e-9);
  EXPECT_LT((co.rotation_rad - rotation).norm(), 1e-9);
  EXPECT_THROW(coarse_orientation(lines, Eigen::Matrix3d::Zero()), Error);
}

// ---- fine orientation (eqs 9-12) ----

TEST(FineOrientation, CornersAreTheLineIntersections) {
  const auto levers = b_levers(0.0, {0, 0});
  const auto corners = lever_corners(levers);
  ASSERT_EQ(corners.size(), 3u);
  // Lever 1 points along +X: P1 (counter-clockwise) above the axis, i.e. at smaller v.
  EXPECT_LT((corners[0].p - img({kLeverFace, kHalfLever})).norm(), 1e-9);
  EXPECT_LT((corners[0].q - img({kLeverFace, -kHalfLever})).norm(), 1e-9);
  // The chord |P_r Q_r| is 0.6 mm (paper).
  EXPECT_NEAR((corners[2].p - corners[2].q).norm(), 0.6 * kS, 1e-9);
  std::vector<LeverLines> bad = levers;
  bad[1].p = bad[1].b;
  EXPECT_THROW(lever_corners(bad), Error);
}

TEST(FineOrientation, CornersAtTheLeversWidthKeepTheirMiddleAndFace) {
  // Corners found 1.5 px outside each side edge (the lever 3 px too wide), the whole lever 4 px off.
  auto corners = lever_corners(b_levers(0.0, {4.0, -4.0}));
  for (LeverCorners& c : corners) {
    const Eigen::Vector2d along = (c.p - c.q).normalized();
    c.p += 1.5 * along;
    c.q -= 1.5 * along;
  }
  const auto at_width = corners_at_width(corners, 0.6 * kS);
  const auto truth = lever_corners(b_levers(0.0, {4.0, -4.0}));
  ASSERT_EQ(at_width.size(), 3u);
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_LT((at_width[r].p - truth[r].p).norm(), 1e-9) << r;
    EXPECT_LT((at_width[r].q - truth[r].q).norm(), 1e-9) << r;
  }
  EXPECT_THROW(corners_at_width(corners, 0.0), Error);
  corners[1].q = corners[1].p;
  EXPECT_THROW(corners_at_width(corners, 0.6 * kS), Error);
}

TEST(FineOrientation, TranslationMinimisesTheDistanceSumBothWays) {
  const Eigen::Vector2d shift(11.3, -6.8);
  const auto corners = lever_corners(b_levers(0.0, shift));
  const auto grooves = groove_lines();
  // The levers' faces sit 10 um = 4.35 px inside the groove bottoms, so S cannot reach 0; by
  // symmetry least squares finds the image shift.
  const Eigen::Vector2d t_ls = corner_translation(corners, grooves, FineObjective::kLeastSquares);
  EXPECT_LT((t_ls - shift).norm(), 1e-6);
  // L1 is the exact minimum of eq (10): no nearby translation does better...
  const Eigen::Vector2d t1 = corner_translation(corners, grooves, FineObjective::kL1);
  const double s1 = corner_distance_sum(corners, grooves, t1);
  for (double du : {-0.5, 0.0, 0.5}) {
    for (double dv : {-0.5, 0.0, 0.5}) {
      EXPECT_GE(corner_distance_sum(corners, grooves, t1 + Eigen::Vector2d(du, dv)), s1 - 1e-9);
    }
  }
  // ... but it is flat here (the three normals sum to zero): the least-squares translation has
  // the same S, and the L1 vertex lies up to 2 x 4.35 px away from it.
  EXPECT_NEAR(corner_distance_sum(corners, grooves, t_ls), s1, 1e-6);
  EXPECT_NEAR(s1, 6 * 0.01 * kS, 1e-6);
  EXPECT_LT((t1 - shift).norm(), 2 * 0.01 * kS + 1e-6);
  // With one lever measured off its groove, S is no longer flat: L1 ignores the outlier better.
  auto skewed = corners;
  skewed[0].p += Eigen::Vector2d(6.0, 0.0);
  skewed[0].q += Eigen::Vector2d(6.0, 0.0);
  EXPECT_LE(corner_distance_sum(skewed, grooves, corner_translation(skewed, grooves, FineObjective::kL1)),
            corner_distance_sum(skewed, grooves, corner_translation(skewed, grooves, FineObjective::kLeastSquares)) + 1e-9);
  std::vector<Line2d> parallel(3, grooves[0]);
  EXPECT_THROW(corner_translation(corners, parallel, FineObjective::kL1), Error);
  EXPECT_THROW(corner_translation(corners, parallel, FineObjective::kLeastSquares), Error);
}

TEST(FineOrientation, EpsilonRuleSaysWhichWayToTurn) {
  const cv::Mat region = a_region();
  const auto grooves = groove_lines();
  const Eigen::Vector2d shift(-23.0, 15.0);  // B's image taken elsewhere
  // Lateral clearance 10 um at 1.5 mm radius: turns beyond ~0.38 deg put a corner in a wall.
  const FineOrientation aligned = fine_orientation(lever_corners(b_levers(deg_to_rad(0.1), shift)), grooves, region);
  EXPECT_EQ(aligned.delta_theta_c1_rad, 0.0);
  EXPECT_FALSE(aligned.both_in_region);
  EXPECT_LT((aligned.translation - shift).norm(), 0.05);

  const FineOrientation ccw = fine_orientation(lever_corners(b_levers(deg_to_rad(0.6), shift)), grooves, region);
  EXPECT_EQ(ccw.delta_theta_c1_rad, deg_to_rad(0.03));
  EXPECT_TRUE(ccw.p_in_region[0] && ccw.p_in_region[1] && ccw.p_in_region[2]);
  EXPECT_FALSE(ccw.q_in_region[0] || ccw.q_in_region[1] || ccw.q_in_region[2]);

  const FineOrientation cw = fine_orientation(lever_corners(b_levers(deg_to_rad(-0.6), shift)), grooves, region);
  EXPECT_EQ(cw.delta_theta_c1_rad, -deg_to_rad(0.03));

  // Corners pushed outwards past the groove bottoms: P and Q both in R, eq (12) has no case.
  FineOrientationOptions deep;
  deep.inset_px = -0.0;
  auto levers = b_levers(0.0, shift);
  auto corners = lever_corners(levers);
  std::vector<LeverCorners> spread;
  for (const auto& c : corners) {
    const Eigen::Vector2d out = (0.5 * (c.p + c.q) - kCentre - shift).normalized();
    spread.push_back({c.p + 30.0 * out + 30.0 * (c.p - c.q).normalized(), c.q + 30.0 * out - 30.0 * (c.p - c.q).normalized()});
  }
  // Pulling the points apart widens the pair beyond the groove: both fall in the walls.
  const FineOrientation both = fine_orientation(spread, grooves, region, deep);
  EXPECT_TRUE(both.both_in_region);
  EXPECT_EQ(both.delta_theta_c1_rad, 0.0);
  FineOrientationOptions negative;
  negative.epsilon_rad = -1;
  EXPECT_THROW(fine_orientation(corners, grooves, region, negative), Error);
  EXPECT_THROW(fine_orientation(corners, grooves, cv::Mat()), Error);
}

TEST(FineOrientation, OtsuRegionFindsTheBrightPart) {
  const cv::Mat truth = a_region();
  cv::Mat image(truth.size(), CV_8UC1);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 6.0);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      const double g = (truth.at<std::uint8_t>(v, u) ? 180.0 : 40.0) + noise(rng);
      image.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(g);
    }
  }
  const cv::Mat r = otsu_region(image);
  cv::Mat diff;
  cv::bitwise_xor(r, truth, diff);
  // Only the blur at the borders may differ.
  EXPECT_LT(cv::countNonZero(diff), 0.002 * image.total());
  const cv::Rect roi(100, 100, 500, 400);
  const cv::Mat partial = otsu_region(image, roi);
  EXPECT_EQ(cv::countNonZero(partial(cv::Rect(0, 0, 100, 100))), 0);
  EXPECT_THROW(otsu_region(image, cv::Rect(2400, 0, 100, 10)), Error);
  EXPECT_THROW(otsu_region(cv::Mat()), Error);
}

// ---- feature lines and position errors (eqs 13-15) ----

// The nominal paper-000 bench: C1 looks down (u = s x, v = -s y), C2 along +Y (u = s x,
// v = -s z), C3 along -X (u = s y, v = -s z); J in px/mm.
Eigen::Matrix<double, 2, 3> bench_j2() {
  Eigen::Matrix<double, 2, 3> j;
  j << kS, 0, 0, 0, -kS, 0;
  return j;
}
Eigen::Matrix<double, 4, 3> bench_j3() {
  Eigen::Matrix<double, 4, 3> j;
  j << kS, 0, 0, 0, 0, -kS, 0, kS, 0, 0, 0, -kS;
  return j;
}

TEST(FeatureLines, ViewDirectionIsOrientedSoThatLargestVBarIsLeftMost) {
  const Eigen::Matrix<double, 4, 3> j3 = bench_j3();
  // C2's axis is +-Y: J2 V = (0, -+s). Oriented: across (-dv, du) must lower C2's u (= s x).
  const Eigen::Vector2d v2 = oriented_view_direction({0, -1}, bench_j2(), j3.topRows<2>());
  EXPECT_LT((v2 - Eigen::Vector2d(0, 1)).norm(), 1e-12);
  EXPECT_LT((oriented_view_direction({0, 1}, bench_j2(), j3.topRows<2>()) - v2).norm(), 1e-12);
  const Eigen::Vector2d v3 = oriented_view_direction({-1, 0}, bench_j2(), j3.bottomRows<2>());
  EXPECT_LT((v3 - Eigen::Vector2d(1, 0)).norm(), 1e-12);
}

TEST(FeatureLines, FindsTheInvisibleLinesAndThePositionError) {
  const Eigen::Matrix<double, 2, 3> j2 = bench_j2();
  const Eigen::Matrix<double, 4, 3> j3 = bench_j3();
  const auto grooves = groove_lines();
  const Eigen::Vector2d b_shift(-17.0, 9.0);  // B's C1 image offset at measurement time
  const auto levers = b_levers(0.0, b_shift);
  const auto points = groove_points(levers, grooves, b_shift);
  // P'_r lie on the groove lines where B's side lines cross them, in A's frame.
  for (std::size_t r = 0; r < 3; ++r) EXPECT_NEAR(grooves[r].signed_distance(points[r].p), 0.0, 1e-9);
  double x_min = 1e9, x_max = -1e9, y_min = 1e9, y_max = -1e9;
  for (const auto& c : points) {
    for (const Eigen::Vector2d& p : {c.p, c.q}) {
      const double x = (p.x() - kCentre.x()) / kS, y = -(p.y() - kCentre.y()) / kS;
      x_min = std::min(x_min, x), x_max = std::max(x_max, x), y_min = std::min(y_min, y), y_max = std::max(y_max, y);
    }
  }
  const double cu = 1223.5;
  auto vertical = [](double u) { return Line2d::through_points({u, 0}, {u, 2000}); };
  // C2 sees A's outer silhouette at x = -+2 mm; C3 at y = -+2 mm.
  struct Cam {
    int rows;
    Eigen::Vector2d v_prime;
    double lo, hi;
  } cams[] = {{0, {0, -1}, x_min, x_max}, {2, {1, 0}, y_min, y_max}};
  double du[2];
  const Eigen::Vector2d b_offset_mm(0.012, -0.007);  // B stands 12 um off in X, -7 um in Y
  for (int k = 0; k < 2; ++k) {
    FeatureLineInput in;
    in.groove_points = points;
    in.a_centre_c1 = kCentre;
    in.a_outer_radius_px = 2.0 * kS;
    in.j2 = j2;
    in.j3_rows = j3.middleRows<2>(cams[k].rows);
    in.view_direction = oriented_view_direction(cams[k].v_prime, j2, in.j3_rows);
    in.a_left = vertical(cu - 2.0 * kS);
    in.a_right = vertical(cu + 2.0 * kS);
    const FeatureLines fl = feature_lines(in);
    EXPECT_NEAR(line_u_at(fl.left, 1500.0), cu + kS * cams[k].lo, 1e-6) << k;
    EXPECT_NEAR(line_u_at(fl.right, 1500.0), cu + kS * cams[k].hi, 1e-6) << k;
    const double off = kS * b_offset_mm(k);
    du[k] = position_error_u(vertical(cu + kS * cams[k].lo + off), vertical(cu + kS * cams[k].hi + off), fl.left,
                             fl.right, 1500.0);
    EXPECT_NEAR(du[k], off, 1e-6);
  }
  const PositionError pe = position_error(du[0], du[1], j3);
  EXPECT_NEAR(pe.translation_mm.x(), 0.012, 1e-9);
  EXPECT_NEAR(pe.translation_mm.y(), -0.007, 1e-9);
  EXPECT_NEAR(pe.translation_mm.z(), 0.0, 1e-9);
  EXPECT_EQ(pe.image_error_px(1), 0.0);
  EXPECT_THROW(position_error(1, 1, Eigen::Matrix<double, 4, 3>::Zero()), Error);
  EXPECT_THROW(line_u_at(Line2d::through_points({0, 0}, {100, 1}), 0.0), Error);
}

TEST(FeatureLines, RefusesBadInput) {
  FeatureLineInput in;
  EXPECT_THROW(feature_lines(in), Error);
  in.groove_points = {{{1, 2}, {3, 4}}};
  in.a_outer_radius_px = 0;
  EXPECT_THROW(feature_lines(in), Error);
  EXPECT_THROW(c1_to_side_camera(Eigen::Matrix<double, 2, 3>::Zero(), bench_j3().topRows<2>()), Error);
  EXPECT_THROW(groove_points(b_levers(0, {0, 0}), {}, {0, 0}), Error);
}

}  // namespace
}  // namespace loupe::tracking
