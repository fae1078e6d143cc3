#include "tracking/bright_rod_end.h"

#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "synthetic_edges.h"

namespace loupe::tracking {
namespace {

// A bright peg 7 px wide (as CCD-2 sees paper 002's micropeg) running left to its tip at
// (95.3, 119.2), slightly tilted: the half-strip convolved with a Gaussian of sigma_px, which is
// separable along and across the peg, sampled at the pixel centres; its axis directed to the tip.
struct Peg {
  Eigen::Vector2d back{230.0, 121.0}, tip{95.3, 119.2};
  cv::Mat image;
  Line2d axis = Line2d::through_points(back, tip);
};

Peg make_peg(double sigma_px, double noise_sigma) {
  Peg p;
  const Eigen::Vector2d d = (p.tip - p.back).normalized(), n(-d.y(), d.x());
  auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  const double dark = 20, bright = 90, half_width = 3.5;
  cv::Mat value(240, 260, CV_64F);
  for (int y = 0; y < value.rows; ++y) {
    for (int x = 0; x < value.cols; ++x) {
      const Eigen::Vector2d q = Eigen::Vector2d(x, y) - p.tip;
      const double behind = -q.dot(d), across = q.dot(n);  // behind the tip along the peg, across it
      const double along_factor = phi(behind / sigma_px);
      const double across_factor = phi((across + half_width) / sigma_px) - phi((across - half_width) / sigma_px);
      value.at<double>(y, x) = dark + (bright - dark) * along_factor * across_factor;
    }
  }
  p.image = loupe::testing::quantise_with_noise(value, noise_sigma, 1);
  return p;
}

// Sharp to soft ends (the peg in focus in CCD-2, out of focus in CCD-3), the prediction 12 px beyond
// the end and off the axis. Smoothed back into 8 bits, a soft end's fall went in steps of one grey
// level and the end moved by up to 0.25 px with its place in the pixel (sigma 2 px: 0.21 here).
TEST(BrightRodEnd, FindsTheEndOfABlurredPegWhereItIs) {
  for (double sigma : {0.5, 0.8, 1.2, 2.0, 3.0}) {
    const Peg p = make_peg(sigma, 0.0);
    RodEndSearch s;
    s.around = p.tip + Eigen::Vector2d(-12, 3);
    const RodEnd end = find_bright_rod_end(p.image, p.axis, s);
    ASSERT_TRUE(end.ok()) << end.failure;
    EXPECT_LT((end.end_px - p.tip).norm(), 0.1) << "sigma " << sigma;
    EXPECT_GT(end.step, 10.0) << "sigma " << sigma;
  }
}

TEST(BrightRodEnd, FindsTheEndOfANoisyPegToAFifthOfAPixel) {
  // 2 grey levels of noise on a 70-level peg.
  const Peg p = make_peg(1.5, 2.0);
  RodEndSearch s;
  s.around = p.tip + Eigen::Vector2d(8, -2);
  const RodEnd end = find_bright_rod_end(p.image, p.axis, s);
  ASSERT_TRUE(end.ok()) << end.failure;
  EXPECT_LT((end.end_px - p.tip).norm(), 0.2);
}

TEST(BrightRodEnd, NoFallAlongTheAxisIsAFailureThatSaysSo) {
  const Peg p = make_peg(1.0, 1.0);
  RodEndSearch s;
  s.around = p.back + Eigen::Vector2d(-60, 0);  // along the peg's body, its end beyond the search
  s.search_px = 30;
  const RodEnd end = find_bright_rod_end(p.image, p.axis, s);
  EXPECT_FALSE(end.ok());
  EXPECT_NE(end.failure.find("no fall of brightness"), std::string::npos) << end.failure;
}

TEST(BrightRodEnd, ASearchOutsideTheImageIsAFailureThatSaysSo) {
  const Peg p = make_peg(1.0, 0.0);
  RodEndSearch s;
  s.around = {-500, 119};  // on the axis's line, far left of the frame
  s.search_px = 30;
  const RodEnd end = find_bright_rod_end(p.image, p.axis, s);
  EXPECT_FALSE(end.ok());
  EXPECT_NE(end.failure.find("outside the image"), std::string::npos) << end.failure;
}

TEST(BrightRodEnd, RefusesImagesThatAreNotGreyAndEmptySearches) {
  const Peg p = make_peg(1.0, 0.0);
  cv::Mat colour;
  cv::cvtColor(p.image, colour, cv::COLOR_GRAY2BGR);
  EXPECT_THROW(find_bright_rod_end(colour, p.axis, {}), Error);
  RodEndSearch s;
  s.search_px = 0;
  EXPECT_THROW(find_bright_rod_end(p.image, p.axis, s), Error);
}

}  // namespace
}  // namespace loupe::tracking
