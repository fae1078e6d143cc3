#include "assembly/silhouette_pair.h"

#include <cmath>

#include "calib/image_jacobians.h"

namespace loupe::assembly {
namespace {

// The line turned by `turn` (rad) about the middle of its segment; the segment's ends turn with it.
void turn_about_middle(tracking::ExtractedLine& l, double turn) {
  const Eigen::Vector2d m = 0.5 * (l.p1 + l.p2);
  const Eigen::Rotation2Dd r(turn);
  const Eigen::Vector2d n = r * Eigen::Vector2d(l.line.a, l.line.b);
  l.line = Line2d::from_coefficients(n.x(), n.y(), -n.dot(m));
  l.p1 = m + r * (l.p1 - m);
  l.p2 = m + r * (l.p2 - m);
}

}  // namespace

std::optional<double> fit_as_pair(MeasuredLine& first, MeasuredLine& second) {
  if (!first.found || !second.found) return std::nullopt;
  const double d1 = calib::wrap_line_angle(first.found->line.angle() - first.predicted.line.angle());
  const double d2 = calib::wrap_line_angle(second.found->line.angle() - second.predicted.line.angle());
  const double common = 0.5 * (d1 + d2);
  turn_about_middle(*first.found, common - d1);
  turn_about_middle(*second.found, common - d2);
  return common;
}

void fit_silhouette_pairs(std::vector<MeasuredLine>& measured, const std::vector<std::string>& side_cameras) {
  auto find = [&](const std::string& name) -> MeasuredLine* {
    for (MeasuredLine& m : measured) {
      if (m.predicted.name == name) return &m;
    }
    return nullptr;
  };
  for (const std::string& cam : side_cameras) {
    const std::string i = cam.size() > 1 ? cam.substr(1) : cam;  // "C2" -> "2", as the line names
    for (const char* part : {"a", "b"}) {
      MeasuredLine* left = find("L_" + i + part + "4");
      MeasuredLine* right = find("L_" + i + part + "5");
      if (!left || !right) continue;
      const std::optional<double> turn = fit_as_pair(*left, *right);
      // B's tip face turns with its sides.
      MeasuredLine* tip = std::string(part) == "b" ? find("L_" + i + "b_tip") : nullptr;
      if (turn && tip && tip->found) {
        const double own = calib::wrap_line_angle(tip->found->line.angle() - tip->predicted.line.angle());
        turn_about_middle(*tip->found, *turn - own);
      }
    }
  }
}

}  // namespace loupe::assembly
