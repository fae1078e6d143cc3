// The coarse search for a model's rendered edges in an image: a shifted outline is found at its
// shift (to the search's reduced resolution), and an image without it is not matched.
#include "tracking/silhouette_shift.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::tracking {
namespace {

// A bright disc and a bar on a dark background, as a microscope sees a rod's end.
cv::Mat scene_image(cv::Point offset) {
  cv::Mat img(800, 1000, CV_8UC1, cv::Scalar(20));
  cv::circle(img, cv::Point(500, 400) + offset, 120, cv::Scalar(200), cv::FILLED);
  cv::rectangle(img, cv::Rect(cv::Point(300, 600) + offset, cv::Size(400, 60)), cv::Scalar(150), cv::FILLED);
  return img;
}

cv::Mat edges_of(const cv::Mat& img) {
  cv::Mat e;
  cv::Canny(img, e, 50, 100);
  return e;
}

TEST(SilhouetteShift, FindsTheShiftOfTheOutline) {
  const cv::Mat model_edges = edges_of(scene_image({0, 0}));
  cv::Mat image = scene_image({-64, 72});
  cv::Mat noise(image.size(), CV_8UC1);
  cv::randn(noise, 0, 6);
  image += noise;
  const auto s = find_silhouette_shift(image, model_edges);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->shift_px.x(), -64, 4.0);
  EXPECT_NEAR(s->shift_px.y(), 72, 4.0);
  EXPECT_GT(s->score, 0.5);
}

TEST(SilhouetteShift, NothingToMatchIsNotFound) {
  const cv::Mat model_edges = edges_of(scene_image({0, 0}));
  const cv::Mat blank(800, 1000, CV_8UC1, cv::Scalar(20));
  EXPECT_FALSE(find_silhouette_shift(blank, model_edges));
  EXPECT_FALSE(find_silhouette_shift(blank, cv::Mat::zeros(800, 1000, CV_8UC1)));
  EXPECT_THROW(find_silhouette_shift(blank, cv::Mat::zeros(10, 10, CV_8UC1)), Error);
  SilhouetteShiftOptions bad;
  bad.reduce = 0;
  EXPECT_THROW(find_silhouette_shift(blank, model_edges, bad), Error);
}

}  // namespace
}  // namespace loupe::tracking
