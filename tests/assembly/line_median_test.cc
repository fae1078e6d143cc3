// One line from several frames: per line, the median angle and offset, so one frame far off does
// not pull it; a line found in fewer than half the frames is dropped.
#include "assembly/line_median.h"

#include <gtest/gtest.h>

#include <cmath>

#include "calib/image_jacobians.h"
#include "core/error.h"
#include "core/units.h"

namespace loupe::assembly {
namespace {

// A near-vertical segment through (u, 500), turned by `deg` from vertical.
tracking::ExtractedLine side(double u, double deg) {
  tracking::ExtractedLine l;
  const double t = -deg_to_rad(deg);  // the line angle grows as the segment leans to -u going down (v down)
  l.p1 = {u - 300 * std::sin(t), 500 - 300 * std::cos(t)};
  l.p2 = {u + 300 * std::sin(t), 500 + 300 * std::cos(t)};
  l.line = Line2d::through_points(l.p1, l.p2);
  l.confidence = 0.9;
  l.rms_residual_px = 0.1;
  return l;
}

TEST(LineMedian, TheMedianOfEachLineIgnoresOneFrameFarOff) {
  std::vector<std::map<std::string, tracking::ExtractedLine>> frames(3);
  frames[0]["L"] = side(100.2, 0.02);
  frames[1]["L"] = side(101.5, 0.15);  // one frame far off
  frames[2]["L"] = side(100.0, 0.00);
  frames[0]["rare"] = side(10, 0);     // found in one frame of three
  frames[1]["half"] = side(50, 0);
  frames[2]["half"] = side(50.4, 0);
  const auto m = median_of_lines(frames);
  ASSERT_TRUE(m.count("L"));
  EXPECT_FALSE(m.count("rare"));
  ASSERT_TRUE(m.count("half"));
  const Line2d& l = m.at("L").line;
  EXPECT_NEAR(rad_to_deg(calib::wrap_line_angle(l.angle() - frames[2]["L"].line.angle())), 0.02, 1e-6);
  // The offset at the first frame's segment middle is the median of the three (100.2).
  EXPECT_NEAR(std::abs(l.signed_distance({100.2, 500})), 0.0, 1e-6);
  // Oriented like the frames' lines; the segment moved onto it.
  EXPECT_GT(l.a * frames[0]["L"].line.a + l.b * frames[0]["L"].line.b, 0.0);
  EXPECT_NEAR(l.signed_distance(m.at("L").p1), 0.0, 1e-9);
  EXPECT_NEAR(l.signed_distance(m.at("L").p2), 0.0, 1e-9);
}

TEST(LineMedian, OneFrameAsItIsNoFrameAnError) {
  std::vector<std::map<std::string, tracking::ExtractedLine>> one(1);
  one[0]["L"] = side(100, 0.3);
  const auto m = median_of_lines(one);
  EXPECT_EQ(m.at("L").line.c, one[0]["L"].line.c);
  EXPECT_THROW(median_of_lines({}), Error);
}

}  // namespace
}  // namespace loupe::assembly
