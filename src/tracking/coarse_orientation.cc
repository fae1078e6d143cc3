#include "tracking/coarse_orientation.h"

#include <algorithm>

#include <Eigen/LU>
#include <cmath>

#include "core/error.h"
#include "core/units.h"

namespace loupe::tracking {
namespace {

double wrap_half_pi(double a) {
  double w = std::fmod(a + kPi / 2, kPi);
  if (w < 0) w += kPi;
  return w - kPi / 2;
}

}  // namespace

double mean_line_angle_difference(const std::vector<Line2d>& b_lines, const std::vector<Line2d>& a_lines,
                                  const std::string& what) {
  if (b_lines.empty()) throw Error(what + ": no lines");
  if (b_lines.size() != a_lines.size()) {
    throw Error(what + ": " + std::to_string(b_lines.size()) + " lines of B but " +
                std::to_string(a_lines.size()) + " of A");
  }
  double sum = 0.0;
  for (std::size_t r = 0; r < b_lines.size(); ++r) {
    sum += wrap_half_pi(b_lines[r].angle() - a_lines[r].angle());
  }
  return sum / static_cast<double>(b_lines.size());
}

double median_line_angle_difference(const std::vector<Line2d>& b_lines, const std::vector<Line2d>& a_lines,
                                    const std::string& what) {
  mean_line_angle_difference(b_lines, a_lines, what);  // the same checks
  std::vector<double> d;
  for (std::size_t r = 0; r < b_lines.size(); ++r) d.push_back(wrap_half_pi(b_lines[r].angle() - a_lines[r].angle()));
  std::sort(d.begin(), d.end());
  const std::size_t n = d.size();
  return n % 2 == 1 ? d[n / 2] : 0.5 * (d[n / 2 - 1] + d[n / 2]);
}

CoarseOrientation coarse_orientation(const CoarseOrientationLines& lines, const Eigen::Matrix3d& j1) {
  CoarseOrientation out;
  out.image_error_rad(0) = lines.c1_median ? median_line_angle_difference(lines.c1_b, lines.c1_a, "coarse orientation, C1")
                                           : mean_line_angle_difference(lines.c1_b, lines.c1_a, "coarse orientation, C1");
  out.image_error_rad(1) = mean_line_angle_difference(lines.c2_b, lines.c2_a, "coarse orientation, C2");
  out.image_error_rad(2) = mean_line_angle_difference(lines.c3_b, lines.c3_a, "coarse orientation, C3");
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(j1);
  if (!j1.allFinite() || !lu.isInvertible()) throw Error("coarse orientation: J1 is singular");
  out.rotation_rad = lu.solve(out.image_error_rad);
  return out;
}

}  // namespace loupe::tracking
