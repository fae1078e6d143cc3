// The rim of a hole (a dark disc on a bright face) as an ellipse fitted to sub-pixel edge points,
// from a predicted ellipse a few pixels off.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "tracking/circle_edge.h"
#include "tracking/synthetic_edges.h"

namespace loupe::tracking {
namespace {

TEST(CircleEdge, FitsTheRimOfADarkHoleToSubPixel) {
  loupe::testing::EdgeImageSpec spec;
  spec.size = cv::Size(200, 160);
  const Eigen::Vector2d c(100.3, 80.7);
  const double r = 16.5;
  const cv::Mat image = loupe::testing::make_disc_image(c, r, spec, /*dark_disc=*/true);
  EllipseSearch search;
  search.centre = c + Eigen::Vector2d(1.5, -2.0);
  search.semi_major_px = 18.5;
  search.semi_minor_px = 17.0;
  search.angle_rad = 0.4;
  search.polarity = +1;
  const CircleEdge e = extract_circle_edge(image, search);
  ASSERT_TRUE(e.ok()) << e.failure;
  std::printf("[ figures  ] hole rim r = 16.5 px: centre error %.4f px, semi-axes %.4f / %.4f px, rms %.3f px\n",
              (e.centre - c).norm(), e.semi_major_px, e.semi_minor_px, e.rms_residual_px);
  EXPECT_LT((e.centre - c).norm(), 0.05);
  EXPECT_NEAR(e.semi_major_px, r, 0.1);
  EXPECT_NEAR(e.semi_minor_px, r, 0.1);
  EXPECT_GT(e.coverage, 0.9);
  EXPECT_GT(e.confidence, 0.8);
  // The wrong polarity finds no rim.
  search.polarity = -1;
  EXPECT_FALSE(extract_circle_edge(image, search).ok());
}

TEST(CircleEdge, FailsWithAReasonAndRejectsBadInput) {
  const cv::Mat flat(100, 100, CV_8U, cv::Scalar(90));
  EllipseSearch search;
  search.centre = {50.0, 50.0};
  search.semi_major_px = search.semi_minor_px = 20.0;
  const CircleEdge none = extract_circle_edge(flat, search);
  EXPECT_FALSE(none.ok());
  EXPECT_NE(none.failure.find("rays found a rim edge"), std::string::npos) << none.failure;
  search.semi_minor_px = 0.0;
  EXPECT_THROW(extract_circle_edge(flat, search), Error);
  search.semi_minor_px = 20.0;
  search.polarity = 2;
  EXPECT_THROW(extract_circle_edge(flat, search), Error);
}

}  // namespace
}  // namespace loupe::tracking
