// A part's two side lines in a side camera turn together: by the mean of their turns from the
// prediction, each about the middle of its segment; B's tip line turns with B's pair.
#include "assembly/silhouette_pair.h"

#include <gtest/gtest.h>

#include <cmath>

#include "calib/image_jacobians.h"
#include "core/units.h"

namespace loupe::assembly {
namespace {

MeasuredLine measured(const std::string& name, double u, double predicted_deg, double found_deg) {
  auto segment = [&](double deg) {
    const double t = -deg_to_rad(deg);  // the line angle grows as the segment leans to -u going down (v down)
    return std::pair<Eigen::Vector2d, Eigen::Vector2d>{{u - 400 * std::sin(t), 100 - 400 * std::cos(t) + 400},
                                                       {u + 400 * std::sin(t), 100 + 400 * std::cos(t) + 400}};
  };
  MeasuredLine m;
  const auto [p1, p2] = segment(predicted_deg);
  m.predicted = {name, "C2", p1, p2, Line2d::through_points(p1, p2)};
  const auto [f1, f2] = segment(found_deg);
  tracking::ExtractedLine l;
  l.p1 = f1;
  l.p2 = f2;
  l.line = Line2d::through_points(f1, f2);
  m.found = l;
  return m;
}

double turn_deg(const MeasuredLine& m) {
  return rad_to_deg(calib::wrap_line_angle(m.found->line.angle() - m.predicted.line.angle()));
}

TEST(SilhouettePair, BothLinesTakeTheMeanTurnAboutTheirMiddles) {
  std::vector<MeasuredLine> lines = {measured("L_2b4", 800, 0.05, 0.15), measured("L_2b5", 1900, -0.05, -0.1),
                                     measured("L_2a4", 400, 0.0, 0.02), measured("L_2b_tip", 1000, 90, 91)};
  const Eigen::Vector2d mid4 = 0.5 * (lines[0].found->p1 + lines[0].found->p2);
  const Eigen::Vector2d mid_tip = 0.5 * (lines[3].found->p1 + lines[3].found->p2);
  fit_silhouette_pairs(lines, {"C2", "C3"});
  EXPECT_NEAR(turn_deg(lines[0]), 0.025, 1e-9);  // (0.10 + -0.05) / 2
  EXPECT_NEAR(turn_deg(lines[1]), 0.025, 1e-9);
  EXPECT_NEAR(lines[0].found->line.signed_distance(mid4), 0.0, 1e-9);
  // A's pair has one line only here: left alone.
  EXPECT_NEAR(turn_deg(lines[2]), 0.02, 1e-9);
  // B's tip line takes B's pair's turn instead of its own 1 deg, about the middle of its segment.
  EXPECT_NEAR(turn_deg(lines[3]), 0.025, 1e-9);
  EXPECT_NEAR(lines[3].found->line.signed_distance(mid_tip), 0.0, 1e-9);
  // Without B's pair the tip keeps its own angle.
  std::vector<MeasuredLine> tip_alone = {measured("L_2b4", 800, 0.05, 0.15), measured("L_2b_tip", 1000, 90, 91)};
  fit_silhouette_pairs(tip_alone, {"C2", "C3"});
  EXPECT_NEAR(turn_deg(tip_alone[1]), 1.0, 1e-9);
  // A missing line leaves its partner alone.
  MeasuredLine a = measured("x", 100, 0, 0.2), b = measured("y", 900, 0, 0.0);
  b.found.reset();
  EXPECT_FALSE(fit_as_pair(a, b).has_value());
  EXPECT_NEAR(turn_deg(a), 0.2, 1e-9);
}

}  // namespace
}  // namespace loupe::assembly
