#include "assembly/line_median.h"

#include <Eigen/Geometry>
#include <algorithm>

#include "calib/image_jacobians.h"
#include "core/error.h"

namespace loupe::assembly {
namespace {

double median(std::vector<double> v) {
  const std::size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + n / 2, v.end());
  const double hi = v[n / 2];
  if (n % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + n / 2));
}

}  // namespace

std::map<std::string, tracking::ExtractedLine> median_of_lines(
    const std::vector<std::map<std::string, tracking::ExtractedLine>>& frames) {
  if (frames.empty()) throw Error("median of lines: no frames");
  if (frames.size() == 1) return frames.front();
  std::map<std::string, std::vector<const tracking::ExtractedLine*>> by_name;
  for (const auto& f : frames) {
    for (const auto& [name, l] : f) by_name[name].push_back(&l);
  }
  const std::size_t needed = (frames.size() + 1) / 2;
  std::map<std::string, tracking::ExtractedLine> out;
  for (const auto& [name, lines] : by_name) {
    if (lines.size() < needed) continue;
    const tracking::ExtractedLine& first = *lines.front();
    const Eigen::Vector2d middle = 0.5 * (first.p1 + first.p2);
    const Line2d ref = first.line;
    std::vector<double> turns, offsets, confidences, residuals;
    for (const auto* l : lines) {
      // Oriented like the first frame's line (the extractor orients them like the prediction).
      Line2d x = l->line;
      if (x.a * ref.a + x.b * ref.b < 0) x = Line2d{-x.a, -x.b, -x.c};
      turns.push_back(calib::wrap_line_angle(x.angle() - ref.angle()));
      offsets.push_back(x.signed_distance(middle));
      confidences.push_back(l->confidence);
      residuals.push_back(l->rms_residual_px);
    }
    const double turn = median(turns), offset = median(offsets);
    // `middle` lies at signed distance `offset` from the median line: the line passes through
    // middle - offset * normal.
    const Eigen::Rotation2Dd r(turn);
    const Eigen::Vector2d n = r * Eigen::Vector2d(ref.a, ref.b);
    const Eigen::Vector2d through = middle - offset * n;
    tracking::ExtractedLine m = first;
    m.line = Line2d::from_coefficients(n.x(), n.y(), -n.dot(through));
    m.p1 = through + r * (first.p1 - middle);
    m.p2 = through + r * (first.p2 - middle);
    m.confidence = median(confidences);
    m.rms_residual_px = median(residuals);
    out[name] = m;
  }
  return out;
}

}  // namespace loupe::assembly
