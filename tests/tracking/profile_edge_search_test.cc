// The profile edge search on a synthetic blurred step: found where it was drawn, through an
// occluder crossing part of it, and refused with the reason on a flat image.
#include "tracking/profile_edge_search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/line2d.h"

namespace loupe::tracking {
namespace {

// A step of `step` grey levels across the line through (100, 50) at `angle` to the rows, blurred
// by a Gaussian of sigma 3 px (the erf profile, sampled at pixel centres).
cv::Mat step_image(double angle, double step) {
  cv::Mat grey(300, 400, CV_8UC1);
  const Eigen::Vector2d p(100, 50), d(std::cos(angle), std::sin(angle)), n(-d.y(), d.x());
  for (int v = 0; v < grey.rows; ++v) {
    for (int u = 0; u < grey.cols; ++u) {
      const double s = (Eigen::Vector2d(u, v) - p).dot(n);
      grey.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(60.0 + step * 0.5 * (1.0 + std::erf(s / (3.0 * std::sqrt(2.0)))));
    }
  }
  return grey;
}

TEST(ProfileEdgeSearch, FindsABlurredStepFarFromItsPrediction) {
  const double angle = 0.3;
  const cv::Mat smooth = smoothed_for_edge_search(step_image(angle, 20.0), 2.0);
  const Eigen::Vector2d d(std::cos(angle), std::sin(angle)), n(-d.y(), d.x());
  // The prediction: 25 px off across the edge and turned by 1 deg.
  const Eigen::Vector2d p = Eigen::Vector2d(120, 56) + 25.0 * n, q = p + 250.0 * Eigen::Vector2d(std::cos(angle + 0.017), std::sin(angle + 0.017));
  std::string why;
  const auto seg = search_profile_edge(smooth, p, q, 40.0, 0.6, why);
  ASSERT_TRUE(seg) << why;
  const Line2d truth = Line2d::through_points({100, 50}, Eigen::Vector2d(100, 50) + d);
  EXPECT_LT(std::abs(truth.signed_distance((*seg)[0])), 0.15);
  EXPECT_LT(std::abs(truth.signed_distance((*seg)[1])), 0.15);
}

TEST(ProfileEdgeSearch, AnOccluderCrossingPartOfTheEdgeIsLeftOut) {
  const double angle = 0.0;
  cv::Mat grey = step_image(angle, 20.0);
  // A bright bar across the first third of the edge, with edges of its own nearer the prediction.
  cv::rectangle(grey, cv::Rect(40, 20, 90, 26), cv::Scalar(200), cv::FILLED);
  const cv::Mat smooth = smoothed_for_edge_search(grey, 2.0);
  std::string why;
  const auto seg = search_profile_edge(smooth, {30, 40}, {370, 40}, 30.0, 0.6, why);
  ASSERT_TRUE(seg) << why;
  EXPECT_NEAR((*seg)[0].y(), 50.0, 0.2);
  EXPECT_NEAR((*seg)[1].y(), 50.0, 0.2);
}

TEST(ProfileEdgeSearch, AFlatImageSaysHowManyStationsSawAnEdge) {
  const cv::Mat smooth = smoothed_for_edge_search(cv::Mat(200, 200, CV_8UC1, cv::Scalar(90)), 2.0);
  std::string why;
  EXPECT_FALSE(search_profile_edge(smooth, {20, 100}, {180, 100}, 20.0, 0.6, why));
  EXPECT_NE(why.find("stations see an edge"), std::string::npos) << why;
  EXPECT_THROW(search_profile_edge(cv::Mat(10, 10, CV_8UC1), {1, 1}, {8, 8}, 2.0, 0.6, why), Error);
  EXPECT_THROW(smoothed_for_edge_search(cv::Mat(10, 10, CV_8UC3), 1.0), Error);
}

}  // namespace
}  // namespace loupe::tracking
