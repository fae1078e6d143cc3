// Paper 000's line search on a real frame of the simulated bench: B's tip line in C2, whose edge
// bends up by about 8 px where one of B's bottom faces takes over from the next, so that no Hough
// segment along it is long enough, is found by profiles; a line without that fallback is reported
// not found, with why.
//
// data/b_tip_stepped_c2.png: columns 840-1109, rows 1380-1509 of C2's frame after the Jacobian
// run's return along mz on the bench of trial seed 2569293373224866520 (`loupe trials --seed 1`,
// trial 1), where that run failed before the fallback ("J3, B's tip corners in camera 2").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "assembly/paper000_features.h"

namespace loupe::assembly {
namespace {

cv::Mat tip_frame() {
  const char* source = std::getenv("LOUPE_SOURCE_DIR");
  if (source == nullptr) return {};
  return cv::imread((std::filesystem::path(source) / "tests/assembly/data/b_tip_stepped_c2.png").string(),
                    cv::IMREAD_GRAYSCALE);
}

// The run's prediction there (the nominal line moved by the shift found at its first frame), in
// the crop's pixels.
PredictedLine predicted(const std::string& name) {
  PredictedLine p;
  p.name = name;
  p.camera = "C2";
  p.p1 = {15.262, 66.31};
  p.p2 = {254.57, 68.78};
  p.line = Line2d::through_points(p.p1, p.p2);
  return p;
}

double v_at(const Line2d& l, double u) { return -(l.a * u + l.c) / l.b; }

TEST(Paper000FeatureSearch, BsBentTipEdgeIsFoundByProfilesWhereNoHoughSegmentIsLongEnough) {
  const cv::Mat image = tip_frame();
  ASSERT_FALSE(image.empty()) << "LOUPE_SOURCE_DIR not set, or tests/assembly/data/b_tip_stepped_c2.png missing";
  FeatureMeasureOptions hough_only;
  hough_only.profile_fallback_lines.clear();
  const std::vector<MeasuredLine> before = measure_lines(image, {predicted("L_2b_tip")}, hough_only);
  ASSERT_EQ(before.size(), 1u);
  EXPECT_FALSE(before[0].found);
  EXPECT_NE(before[0].failure.find("no segment of at least 95 px"), std::string::npos) << before[0].failure;

  const FeatureMeasureOptions options;
  const std::vector<MeasuredLine> m = measure_lines(image, {predicted("L_2b_tip"), predicted("L_2b4")}, options);
  ASSERT_EQ(m.size(), 2u);
  ASSERT_TRUE(m[0].found) << m[0].failure;
  EXPECT_TRUE(m[0].failure.empty());
  // Along the part of the edge that most of it follows, near the prediction (which the first
  // frame placed within a pixel or two), not on the raised stretch 8 px above.
  for (const double u : {20.0, 250.0}) {
    EXPECT_NEAR(v_at(m[0].found->line, u), v_at(predicted("").line, u), 2.0) << "at u = " << u;
  }
  EXPECT_GE((m[0].found->p2 - m[0].found->p1).norm(), 0.4 * (predicted("").p2 - predicted("").p1).norm());
  // The same search of a line without the fallback finds nothing and says so.
  EXPECT_FALSE(m[1].found) << m[1].found->p1.transpose() << " - " << m[1].found->p2.transpose();
  EXPECT_NE(m[1].failure.find("L_2b4 (C2)"), std::string::npos) << m[1].failure;
  EXPECT_EQ(m[1].failure.find("by profiles"), std::string::npos) << m[1].failure;
  // With nothing to find, the fallback's reason is given too.
  const cv::Mat blank(image.size(), CV_8UC1, cv::Scalar(190));
  const std::vector<MeasuredLine> none = measure_lines(blank, {predicted("L_3b_tip")}, options);
  ASSERT_EQ(none.size(), 1u);
  EXPECT_FALSE(none[0].found);
  EXPECT_NE(none[0].failure.find("by profiles: "), std::string::npos) << none[0].failure;
}

}  // namespace
}  // namespace loupe::assembly
