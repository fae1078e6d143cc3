#include "render/overlay.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe {
namespace {

// A fake rendering: part 1 on the left half's square, part 2 on the right.
RenderResult fake_rendering() {
  RenderResult r;
  r.color = cv::Mat(100, 200, CV_8UC3, cv::Scalar(0, 0, 200));
  r.part_ids = cv::Mat::zeros(100, 200, CV_16UC1);
  r.part_ids(cv::Rect(20, 20, 40, 40)).setTo(1);
  r.part_ids(cv::Rect(120, 20, 40, 40)).setTo(2);
  cv::compare(r.part_ids, 0, r.mask, cv::CMP_NE);
  r.edges = cv::Mat::zeros(100, 200, CV_8UC1);
  cv::rectangle(r.edges, cv::Rect(20, 20, 40, 40), cv::Scalar(255), 1);
  r.part_names = {"background", "a/x", "b/y"};
  return r;
}

TEST(Overlay, BlendsOnlyWhereCovered) {
  const cv::Mat real(100, 200, CV_8UC1, cv::Scalar(100));
  OverlayOptions o;
  o.opacity = 0.5;
  const cv::Mat out = compose_overlay(real, fake_rendering(), o);
  EXPECT_EQ(out.type(), CV_8UC3);
  EXPECT_EQ(out.at<cv::Vec3b>(5, 5), cv::Vec3b(100, 100, 100));     // untouched
  EXPECT_EQ(out.at<cv::Vec3b>(30, 30), cv::Vec3b(50, 50, 150));     // half grey, half red
}

TEST(Overlay, PartColoursAndEdgesOnly) {
  const cv::Mat real(100, 200, CV_8UC3, cv::Scalar(0, 0, 0));
  OverlayOptions o;
  o.opacity = 1.0;
  o.part_colors[2] = cv::Scalar(0, 255, 0);
  cv::Mat out = compose_overlay(real, fake_rendering(), o);
  EXPECT_EQ(out.at<cv::Vec3b>(30, 130), cv::Vec3b(0, 255, 0));
  EXPECT_EQ(out.at<cv::Vec3b>(30, 30), cv::Vec3b(0, 0, 200));
  o.edges_only = true;
  o.part_colors.clear();
  out = compose_overlay(real, fake_rendering(), o);
  EXPECT_EQ(out.at<cv::Vec3b>(20, 30), cv::Vec3b(0, 255, 255));  // on the outline
  EXPECT_EQ(out.at<cv::Vec3b>(40, 40), cv::Vec3b(0, 0, 0));      // inside, not an edge
}

TEST(Overlay, AnnotationIsDrawnAtItsPixel) {
  const cv::Mat real(100, 200, CV_8UC1, cv::Scalar(0));
  OverlayOptions o;
  const cv::Mat out = compose_overlay(real, fake_rendering(), o,
                                      {{"hole_centre", {100.0, 80.0}, Eigen::Vector3d(1, 2, 3)}});
  EXPECT_EQ(out.at<cv::Vec3b>(80, 100), cv::Vec3b(0, 255, 0));  // the marker's centre
}

TEST(Overlay, ErrorsNameTheProblem) {
  OverlayOptions o;
  EXPECT_THAT([&] { compose_overlay(cv::Mat(50, 50, CV_8UC1), fake_rendering(), o); },
              ::testing::ThrowsMessage<Error>(::testing::HasSubstr("differ in size")));
  RenderResult no_mask = fake_rendering();
  no_mask.mask.release();
  EXPECT_THROW(compose_overlay(cv::Mat(100, 200, CV_8UC1), no_mask, o), Error);
  o.opacity = 2;
  EXPECT_THROW(compose_overlay(cv::Mat(100, 200, CV_8UC1), fake_rendering(), o), Error);
}

}  // namespace
}  // namespace loupe
