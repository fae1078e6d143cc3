#include "tracking/bright_rod_axis.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "synthetic_edges.h"

namespace loupe::tracking {
namespace {

using loupe::testing::EdgeImageSpec;
using loupe::testing::make_polygon_image;

// A rod of `width` px from `back` to `tip` (its two long sides and its ends), as a polygon.
std::vector<Eigen::Vector2d> rod_polygon(const Eigen::Vector2d& back, const Eigen::Vector2d& tip, double width) {
  const Eigen::Vector2d d = (tip - back).normalized(), n(-d.y(), d.x());
  return {back + 0.5 * width * n, tip + 0.5 * width * n, tip - 0.5 * width * n, back - 0.5 * width * n};
}

// The angle between two directions (deg).
double angle_deg(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::acos(std::clamp(std::abs(a.normalized().dot(b.normalized())), 0.0, 1.0)) * 180.0 / 3.14159265358979;
}

// A defocused rod as CCD-3 sees the peg (edges spread over about 10 px), 0.84 deg from the
// image's vertical, searched from a prediction 9 px to the side and 1 deg off, short of the tip.
struct BlurredRod {
  Eigen::Vector2d back{121.3, 300.0}, tip{117.8, 60.0};
  RodAxis found;
  Line2d truth() const { return Line2d::through_points(back, tip); }
  double back_error_px() const { return std::abs(truth().signed_distance(found.axis.project(back))); }
  double tip_error_px() const { return std::abs(truth().signed_distance(found.axis.project(tip))); }
};

BlurredRod find_blurred_rod(double noise_sigma) {
  BlurredRod rod;
  EdgeImageSpec spec;
  spec.size = cv::Size(240, 320);
  spec.dark = 25;
  spec.bright = 110;
  spec.sigma_px = 3.5;
  spec.noise_sigma = noise_sigma;
  const cv::Mat image = make_polygon_image(rod_polygon(rod.back, rod.tip, 27.0), spec);
  RodAxisSearch search;
  search.from = rod.back + Eigen::Vector2d(9, -20);
  search.to = rod.tip + Eigen::Vector2d(13, 40);
  search.search_px = 30;
  search.expected_width_px = 27.0;
  rod.found = find_bright_rod_axis(image, search);
  if (rod.found.ok()) EXPECT_GT(rod.found.axis.direction().dot(search.to - search.from), 0.0);  // directed like the prediction
  return rod;
}

// The axis within end_px of the truth at both ends and angle_deg of its direction, every station
// used, the width within width_px.
void expect_found(double noise_sigma, double end_px, double angle_deg_max, double width_px) {
  const BlurredRod rod = find_blurred_rod(noise_sigma);
  ASSERT_TRUE(rod.found.ok()) << rod.found.failure;
  EXPECT_LT(rod.back_error_px(), end_px);
  EXPECT_LT(rod.tip_error_px(), end_px);
  EXPECT_LT(angle_deg(rod.found.axis.direction(), rod.tip - rod.back), angle_deg_max);
  EXPECT_NEAR(rod.found.width_px, 27.0, width_px);
  EXPECT_EQ(rod.found.used, rod.found.stations);
}

TEST(BrightRodAxis, FindsTheAxisOfABlurredRodWithoutBias) { expect_found(0.0, 0.01, 0.005, 0.05); }

TEST(BrightRodAxis, FindsTheAxisOfANoisyBlurredRodToAFifthOfAPixel) {
  // 2 grey levels of noise on an 85-level step: over 8 noise seeds the stations scattered by
  // 0.15-0.21 px and the axis turned by 0.02-0.09 deg (0.05 deg rms), its ends 0.19 px at most.
  expect_found(2.0, 0.25, 0.12, 0.3);
  EXPECT_LT(find_blurred_rod(2.0).found.rms_px, 0.25);
}

TEST(BrightRodAxis, StationsOnAWiderPartBehindTheRodDropOut) {
  EdgeImageSpec spec;
  spec.size = cv::Size(200, 300);
  spec.dark = 20;
  spec.bright = 120;
  spec.sigma_px = 1.5;
  spec.noise_sigma = 2.0;
  // A thin rod in front of a jaw three times as wide, off-centre: a width-blind fit would follow
  // the jaw's edges.
  const Eigen::Vector2d back(100, 280), tip(100, 40);
  const cv::Mat rod = make_polygon_image(rod_polygon(back, tip, 12.0), spec);
  const cv::Mat jaw = make_polygon_image(rod_polygon(Eigen::Vector2d(110, 290), Eigen::Vector2d(110, 200), 36.0), spec);
  cv::Mat image;
  cv::max(rod, jaw, image);
  RodAxisSearch search;
  search.from = Eigen::Vector2d(102, 280);
  search.to = Eigen::Vector2d(102, 50);
  search.search_px = 25;
  search.expected_width_px = 12.0;
  const RodAxis found = find_bright_rod_axis(image, search);
  ASSERT_TRUE(found.ok()) << found.failure;
  EXPECT_LT(found.used, found.stations);  // the stations over the jaw failed the width test
  EXPECT_LT(std::abs(found.axis.signed_distance({100, 150})), 0.15);
  EXPECT_LT(angle_deg(found.axis.direction(), tip - back), 0.1);
  EXPECT_NEAR(found.width_px, 12.0, 1.5);
}

TEST(BrightRodAxis, SaysWhyWhereThereIsNoRod) {
  EdgeImageSpec spec;
  spec.size = cv::Size(160, 160);
  // Only a wide bright slab: no rise and fall a rod's width apart.
  const cv::Mat image = make_polygon_image({{20, 10}, {140, 10}, {140, 150}, {20, 150}}, spec);
  RodAxisSearch search;
  search.from = Eigen::Vector2d(80, 140);
  search.to = Eigen::Vector2d(80, 20);
  search.expected_width_px = 10.0;
  const RodAxis found = find_bright_rod_axis(image, search);
  EXPECT_FALSE(found.ok());
  EXPECT_NE(found.failure.find("stations see a bright rod"), std::string::npos) << found.failure;

  search.from = Eigen::Vector2d(500, 500);
  search.to = Eigen::Vector2d(600, 600);
  EXPECT_FALSE(find_bright_rod_axis(image, search).ok());
}

TEST(BrightRodAxis, RejectsBadInput) {
  const cv::Mat colour(50, 50, CV_8UC3, cv::Scalar::all(0));
  RodAxisSearch search;
  search.from = Eigen::Vector2d(10, 10);
  search.to = Eigen::Vector2d(10, 40);
  EXPECT_THROW(find_bright_rod_axis(colour, search), Error);
  const cv::Mat grey(50, 50, CV_8UC1, cv::Scalar::all(0));
  search.to = search.from;
  EXPECT_THROW(find_bright_rod_axis(grey, search), Error);
  search.to = Eigen::Vector2d(10, 40);
  search.expected_width_px = 0;
  EXPECT_THROW(find_bright_rod_axis(grey, search), Error);
}

}  // namespace
}  // namespace loupe::tracking
