#include "render/distortion_warp.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "core/error.h"

namespace loupe {
namespace {

TEST(DistortionWarp, EachDistortedPixelSamplesWhereOpenCvUndistortsIt) {
  const PinholeIntrinsics in{900, 880, 0, 321.3, 238.9, {-0.21, 0.09, 0.0012, -0.0008, -0.01}};
  const cv::Size size(640, 480);
  const DistortionWarp warp(in, size);
  // Ideal image whose value is its own u (resp. v) coordinate: the warped image then holds, at
  // each distorted pixel, the ideal coordinate it sampled.
  cv::Mat ramp_u(size, CV_32FC1), ramp_v(size, CV_32FC1);
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      ramp_u.at<float>(v, u) = static_cast<float>(u);
      ramp_v.at<float>(v, u) = static_cast<float>(v);
    }
  }
  const cv::Mat got_u = warp.apply(ramp_u), got_v = warp.apply(ramp_v);
  std::vector<cv::Point2d> distorted, ideal;
  for (int v = 40; v < size.height - 40; v += 37) {
    for (int u = 40; u < size.width - 40; u += 41) distorted.emplace_back(u, v);
  }
  const cv::Mat K = (cv::Mat_<double>(3, 3) << in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << in.distortion[0], in.distortion[1],
                     in.distortion[2], in.distortion[3], in.distortion[4]);
  cv::undistortPoints(distorted, ideal, K, D, cv::noArray(), K,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  double worst = 0;
  for (std::size_t i = 0; i < distorted.size(); ++i) {
    const int u = static_cast<int>(distorted[i].x), v = static_cast<int>(distorted[i].y);
    worst = std::max(worst, std::hypot(got_u.at<float>(v, u) - ideal[i].x, got_v.at<float>(v, u) - ideal[i].y));
  }
  EXPECT_LT(worst, 1.0 / 32 + 1e-3);  // cv::remap's sub-pixel steps

  // The maps themselves: projecting each source point with the distortion (cv::projectPoints)
  // must give back the distorted pixel.
  std::vector<cv::Point3d> rays;
  for (const auto& d : distorted) {
    const cv::Point2f s = warp.source(static_cast<int>(d.x), static_cast<int>(d.y));
    rays.emplace_back((s.x - in.cx) / in.fx, (s.y - in.cy) / in.fy, 1.0);
  }
  std::vector<cv::Point2d> reprojected;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, reprojected);
  double worst_map = 0;
  for (std::size_t i = 0; i < distorted.size(); ++i) {
    worst_map = std::max(worst_map, cv::norm(reprojected[i] - distorted[i]));
  }
  EXPECT_LT(worst_map, 1e-3);
}

TEST(DistortionWarp, NoDistortionIsTheIdentity) {
  const PinholeIntrinsics in{500, 500, 0, 100, 80, {0, 0, 0, 0, 0}};
  const DistortionWarp warp(in, {200, 160});
  cv::Mat img(160, 200, CV_8UC1);
  cv::randu(img, 0, 255);
  EXPECT_EQ(cv::norm(warp.apply(img, cv::INTER_NEAREST), img, cv::NORM_INF), 0);
}

TEST(DistortionWarp, RejectsAnImageOfAnotherSize) {
  const DistortionWarp warp(PinholeIntrinsics{500, 500, 0, 100, 80, {0.1, 0, 0, 0, 0}}, {200, 160});
  EXPECT_THROW(warp.apply(cv::Mat(100, 100, CV_8UC1)), Error);
}

}  // namespace
}  // namespace loupe
