// Otsu segmentation of a part's region (paper 000's R) on synthetic discs with known area.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "tracking/otsu_region.h"
#include "tracking/synthetic_edges.h"

namespace loupe::tracking {
namespace {

TEST(OtsuRegion, SegmentsADarkPartWithItsArea) {
  loupe::testing::EdgeImageSpec spec;
  spec.dark = 40, spec.bright = 200;
  const Eigen::Vector2d c(150.4, 110.2);
  const double r = 60.0;
  const cv::Mat image = loupe::testing::make_disc_image(c, r, spec, /*dark_disc=*/true);
  const OtsuRegion region = segment_otsu_region(image, {});
  ASSERT_TRUE(region.ok()) << region.failure;
  EXPECT_GT(region.separability, 0.9);
  EXPECT_GT(region.threshold, 40.0);
  EXPECT_LT(region.threshold, 200.0);
  const double area = std::numbers::pi * r * r;
  EXPECT_NEAR(region.area_px, area, 0.01 * area);
  EXPECT_TRUE(region.contains(c));
  EXPECT_TRUE(region.contains(c + Eigen::Vector2d(r - 2.0, 0.0)));
  EXPECT_FALSE(region.contains(c + Eigen::Vector2d(r + 2.0, 0.0)));
  EXPECT_FALSE(region.contains({-5.0, 3.0}));
  EXPECT_EQ(region.mask.size(), image.size());
}

TEST(OtsuRegion, KeepsTheComponentHoldingThePredictedPointInTheRoi) {
  loupe::testing::EdgeImageSpec spec;
  spec.dark = 40, spec.bright = 200;
  cv::Mat image = loupe::testing::make_disc_image({80.0, 120.0}, 30.0, spec, true);
  const cv::Mat second = loupe::testing::make_disc_image({230.0, 120.0}, 45.0, spec, true);
  cv::min(image, second, image);
  RegionSearch search;
  search.inside_point = Eigen::Vector2d(80.0, 120.0);
  const OtsuRegion small = segment_otsu_region(image, search);
  ASSERT_TRUE(small.ok()) << small.failure;
  EXPECT_NEAR(small.area_px, std::numbers::pi * 900.0, 30.0);
  EXPECT_FALSE(small.contains({230.0, 120.0}));
  // Without a point: the largest. In a roi: only pixels in it.
  EXPECT_NEAR(segment_otsu_region(image, {}).area_px, std::numbers::pi * 45.0 * 45.0, 60.0);
  RegionSearch roi;
  roi.roi = cv::Rect(0, 0, 160, 240);
  const OtsuRegion left = segment_otsu_region(image, roi);
  ASSERT_TRUE(left.ok()) << left.failure;
  EXPECT_TRUE(left.contains({80.0, 120.0}));
  // A bright part: the background around the discs is the region.
  RegionSearch bright;
  bright.part_is_dark = false;
  bright.inside_point = Eigen::Vector2d(5.0, 5.0);
  const OtsuRegion background = segment_otsu_region(image, bright);
  ASSERT_TRUE(background.ok()) << background.failure;
  EXPECT_FALSE(background.contains({80.0, 120.0}));
  // The predicted point on the wrong class: a failure with the reason.
  search.inside_point = Eigen::Vector2d(5.0, 5.0);
  const OtsuRegion wrong = segment_otsu_region(image, search);
  EXPECT_FALSE(wrong.ok());
  EXPECT_NE(wrong.failure.find("not on the dark class"), std::string::npos) << wrong.failure;
}

TEST(OtsuRegion, FailsOnAnImageWithoutTwoClassesAndRejectsBadInput) {
  loupe::testing::EdgeImageSpec spec;
  cv::Mat flat(100, 100, CV_64F, cv::Scalar(120.0));
  const OtsuRegion none = segment_otsu_region(loupe::testing::quantise_with_noise(flat, 3.0, 1), {});
  EXPECT_FALSE(none.ok());
  EXPECT_NE(none.failure.find("no two grey classes"), std::string::npos) << none.failure;
  RegionSearch outside;
  outside.roi = cv::Rect(200, 200, 10, 10);
  EXPECT_THROW(segment_otsu_region(cv::Mat(100, 100, CV_8U, cv::Scalar(1)), outside), Error);
  EXPECT_THROW(segment_otsu_region(cv::Mat(), {}), Error);
  OtsuRegionOptions bad;
  bad.min_area_px = 0;
  EXPECT_THROW(segment_otsu_region(cv::Mat(100, 100, CV_8U, cv::Scalar(1)), {}, bad), Error);
}

}  // namespace
}  // namespace loupe::tracking
