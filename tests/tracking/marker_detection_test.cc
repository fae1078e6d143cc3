// The triangular plate marker T1-T3 (paper 002, §V.A) on a synthetic image: a bright triangle
// whose base is partly hidden under a dark sleeve, found from predicted corners a few pixels off.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "tracking/marker_detection.h"
#include "tracking/synthetic_edges.h"

namespace loupe::tracking {
namespace {

const std::array<Eigen::Vector2d, 3> kT = {Eigen::Vector2d(60.4, 170.2), Eigen::Vector2d(161.7, 40.3),
                                           Eigen::Vector2d(262.1, 171.6)};

cv::Mat marker_image(bool with_sleeve) {
  cv::Mat image = loupe::testing::make_polygon_image({kT[0], kT[1], kT[2]});
  // The sleeve: a dark band over the middle of the base, along the gripper axis (image v).
  if (with_sleeve) cv::rectangle(image, cv::Rect(120, 120, 80, 120), cv::Scalar(30), cv::FILLED);
  return image;
}

TEST(MarkerDetection, FindsT1T2T3ToSubPixelWithTheBasePartlyHidden) {
  for (const bool sleeve : {false, true}) {
    MarkerSearch search;
    search.predicted = {kT[0] + Eigen::Vector2d(2.0, -1.0), kT[1] + Eigen::Vector2d(-1.5, 2.5),
                        kT[2] + Eigen::Vector2d(1.0, 2.0)};
    const MarkerDetection m = detect_triangle_marker(marker_image(sleeve), search);
    ASSERT_TRUE(m.ok()) << m.failure;
    double worst = 0.0;
    for (int i = 0; i < 3; ++i) worst = std::max(worst, (m.t[i] - kT[i]).norm());
    std::printf("[ figures  ] marker T1-T3%s: worst corner error %.4f px\n", sleeve ? " (sleeve over the base)" : "",
                worst);
    EXPECT_LT(worst, 0.15);  // the apex is acute (53 deg): line errors grow at the corner
    EXPECT_GT(m.contrast, 50.0);
    EXPECT_GT(m.confidence, 0.3);
  }
}

TEST(MarkerDetection, ADarkPlateIsNotTheMarker) {
  cv::Mat image = marker_image(false);
  image = 255 - image;
  MarkerSearch search;
  search.predicted = kT;
  const MarkerDetection m = detect_triangle_marker(image, search);
  EXPECT_FALSE(m.ok());
  EXPECT_NE(m.failure.find("not brighter"), std::string::npos) << m.failure;
  MarkerDetectionOptions dark;
  dark.plate_is_bright = false;
  EXPECT_TRUE(detect_triangle_marker(image, search, dark).ok());
}

}  // namespace
}  // namespace loupe::tracking
