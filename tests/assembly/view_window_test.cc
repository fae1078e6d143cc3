// The views' windows onto the camera images: pixel mapping both ways, the reduced image, and the
// camera whose image is the view (the overlay lines up with the reduced frame).
#include "assembly/view_window.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::assembly {
namespace {

Camera pinhole_camera() {
  Camera c;
  c.name = "cam";
  c.width = 2448;
  c.height = 2050;
  PinholeIntrinsics k;
  k.fx = 15000;
  k.fy = 15100;
  k.s = 3;
  k.cx = 1230;
  k.cy = 1020;
  c.intrinsics = k;
  c.cam_from_world.translation() = Eigen::Vector3d(0.2, -0.1, 60);
  return c;
}

TEST(ViewWindow, WholeImageFitsTheView) {
  const ViewWindow w = ViewWindow::whole({2448, 2050}, {640, 640});
  EXPECT_EQ(w.image_rect, cv::Rect(0, 0, 2448, 2050));
  EXPECT_EQ(w.view_size, cv::Size(640, 536));
}

TEST(ViewWindow, PixelMappingRoundTripsAndKeepsPixelCentres) {
  const ViewWindow w{cv::Rect(100, 50, 200, 100), cv::Size(800, 400)};  // 4x magnified
  // The centre of image pixel (100, 50) is the centre of the 4 x 4 view block at the origin.
  const Eigen::Vector2d v = w.to_view({100, 50});
  EXPECT_NEAR(v.x(), 1.5, 1e-12);
  EXPECT_NEAR(v.y(), 1.5, 1e-12);
  const Eigen::Vector2d p(123.25, 77.5);
  EXPECT_NEAR((w.to_image(w.to_view(p)) - p).norm(), 0.0, 1e-12);
}

TEST(ViewWindow, ClampKeepsTheWindowInsideTheImage) {
  const ViewWindow w = clamp_view_window({cv::Rect(2400, -20, 300, 100), cv::Size(300, 100)}, {2448, 2050});
  EXPECT_EQ(w.image_rect, cv::Rect(2148, 0, 300, 100));
}

TEST(ViewWindow, ReducedImageAveragesAndMagnifiedShowsPixels) {
  cv::Mat image(100, 100, CV_8UC1);
  cv::randu(image, 0, 255);
  const cv::Mat small = reduce_to_view(image, {cv::Rect(0, 0, 100, 100), cv::Size(50, 50)});
  ASSERT_EQ(small.size(), cv::Size(50, 50));
  const int mean = (image.at<uchar>(0, 0) + image.at<uchar>(0, 1) + image.at<uchar>(1, 0) + image.at<uchar>(1, 1) + 2) / 4;
  EXPECT_NEAR(small.at<uchar>(0, 0), mean, 1);
  const cv::Mat big = reduce_to_view(image, {cv::Rect(10, 20, 5, 5), cv::Size(40, 40)});
  ASSERT_EQ(big.size(), cv::Size(40, 40));
  EXPECT_EQ(big.at<uchar>(0, 0), image.at<uchar>(20, 10));
  EXPECT_EQ(big.at<uchar>(39, 39), image.at<uchar>(24, 14));
  EXPECT_THROW(reduce_to_view(cv::Mat(), {cv::Rect(0, 0, 1, 1), cv::Size(1, 1)}), Error);
}

TEST(ViewWindow, CameraInViewProjectsWhereTheViewMapsTheImage) {
  const Camera cam = pinhole_camera();
  for (const ViewWindow& w : {ViewWindow{cv::Rect(0, 0, 2448, 2050), cv::Size(612, 512)},
                              ViewWindow{cv::Rect(1000, 900, 300, 200), cv::Size(2400, 1600)}}) {
    const Camera in_view = camera_in_view(cam, w);
    EXPECT_EQ(in_view.width, w.view_size.width);
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.01, 0.02, 0), Eigen::Vector3d(-0.5, 0.3, 1.0)}) {
      const Eigen::Vector2d expected = w.to_view(cam.project(p));
      EXPECT_NEAR((in_view.project(p) - expected).norm(), 0.0, 1e-9);
    }
  }
  Camera tele = cam;
  tele.intrinsics = TelecentricIntrinsics{430, 431, 1224, 1025};
  const ViewWindow w{cv::Rect(500, 400, 600, 500), cv::Size(300, 250)};
  const Eigen::Vector3d p(0.3, -0.2, 5);
  EXPECT_NEAR((camera_in_view(tele, w).project(p) - w.to_view(tele.project(p))).norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace loupe::assembly
