// Corners as intersections of sub-pixel lines (paper 000, eq 9), on a synthetic quadrilateral
// with exactly known sides, found from predicted vertices a few pixels off.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "tracking/corner_features.h"
#include "tracking/synthetic_edges.h"

namespace loupe::tracking {
namespace {

const std::vector<Eigen::Vector2d> kQuad = {{62.3, 48.7}, {251.6, 61.2}, {240.2, 190.4}, {70.9, 170.1}};

TEST(CornerFeatures, FindsThePolygonsCornersToSubPixel) {
  const cv::Mat image = loupe::testing::make_polygon_image(kQuad);
  std::vector<Eigen::Vector2d> predicted = kQuad;
  const Eigen::Vector2d shifts[4] = {{2.5, -1.5}, {-2.0, 2.0}, {1.0, 3.0}, {-3.0, -1.0}};
  for (int i = 0; i < 4; ++i) predicted[i] += shifts[i];
  const PolygonCorners found = extract_polygon_corners(image, predicted);
  ASSERT_EQ(found.found(), 4);
  double worst = 0.0;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(found.corners[i].ok()) << found.corners[i].failure;
    const double err = (found.corners[i].point - kQuad[i]).norm();
    worst = std::max(worst, err);
    EXPECT_LT(err, 0.1) << "corner " << i;
    EXPECT_GT(found.corners[i].confidence, 0.5);
  }
  std::printf("[ figures  ] quadrilateral corners: worst error %.4f px\n", worst);
}

TEST(CornerFeatures, AnOpenChainGivesItsInnerCornersOnly) {
  const cv::Mat image = loupe::testing::make_polygon_image(kQuad);
  const PolygonCorners chain = extract_polygon_corners(image, {kQuad[0], kQuad[1], kQuad[2]}, false);
  ASSERT_EQ(chain.corners.size(), 3u);
  EXPECT_FALSE(chain.corners[0].ok());
  EXPECT_FALSE(chain.corners[2].ok());
  ASSERT_TRUE(chain.corners[1].ok()) << chain.corners[1].failure;
  EXPECT_LT((chain.corners[1].point - kQuad[1]).norm(), 0.1);
}

TEST(CornerFeatures, ReportsMissingSidesAndParallelLines) {
  const cv::Mat flat(240, 320, CV_8U, cv::Scalar(100));
  const PolygonCorners none = extract_polygon_corners(flat, kQuad);
  EXPECT_EQ(none.found(), 0);
  EXPECT_NE(none.corners[0].failure.find("side 3: no edges"), std::string::npos) << none.corners[0].failure;
  ExtractedLine a, b;
  a.line = Line2d::from_coefficients(0.0, 1.0, -5.0);
  b.line = Line2d::from_coefficients(0.001, 1.0, -9.0);
  EXPECT_FALSE(corner_from_lines(a, b).ok());
  b.line = Line2d::from_coefficients(1.0, 0.0, -3.0);
  a.confidence = 0.8, b.confidence = 0.6;
  const Corner c = corner_from_lines(a, b);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c.point.x(), 3.0, 1e-12);
  EXPECT_NEAR(c.point.y(), 5.0, 1e-12);
  EXPECT_NEAR(c.confidence, 0.6, 1e-12);
  EXPECT_THROW(extract_polygon_corners(flat, {kQuad[0], kQuad[1]}), Error);
}

}  // namespace
}  // namespace loupe::tracking
