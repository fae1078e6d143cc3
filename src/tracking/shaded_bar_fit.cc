#include "tracking/shaded_bar_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace loupe::tracking {
namespace {

struct Solve {
  double ss = std::numeric_limits<double>::infinity();
  Eigen::VectorXd x;
};

// The linear least squares for (bg, s0, s1[, s2]) with the bar's middle at c.
Solve solve_at(const std::vector<double>& t, const std::vector<double>& g, double c, double w, double sigma, bool quadratic) {
  const double inv_sqrt2 = 1.0 / std::sqrt(2.0), inv_sqrt2pi = 1.0 / std::sqrt(2.0 * M_PI);
  const int m = quadratic ? 4 : 3;
  Eigen::MatrixXd a(static_cast<Eigen::Index>(t.size()), m);
  Eigen::VectorXd b(static_cast<Eigen::Index>(t.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double d = t[i] - c, zl = (d + 0.5 * w) / sigma, zr = (d - 0.5 * w) / sigma;
    const double pl = inv_sqrt2pi * std::exp(-0.5 * zl * zl), pr = inv_sqrt2pi * std::exp(-0.5 * zr * zr);
    const double inside = 0.5 * (std::erfc(-zl * inv_sqrt2) - std::erfc(-zr * inv_sqrt2));
    const auto r = static_cast<Eigen::Index>(i);
    a(r, 0) = 1.0;
    a(r, 1) = inside;
    a(r, 2) = d * inside + sigma * (pl - pr);
    if (quadratic) a(r, 3) = (d * d + sigma * sigma) * inside + 2 * d * sigma * (pl - pr) + sigma * sigma * (zr * pr - zl * pl);
    b(r) = g[i];
  }
  Solve s;
  const Eigen::MatrixXd ata = a.transpose() * a;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(ata);
  if (ldlt.info() != Eigen::Success) return s;
  s.x = ldlt.solve(a.transpose() * b);
  if (!s.x.allFinite()) return s;
  s.ss = (a * s.x - b).squaredNorm();
  return s;
}

}  // namespace

ShadedBarFit fit_shaded_bar(const std::vector<double>& t, const std::vector<double>& g, double c0, double reach_px,
                            double width_px, double sigma_px, bool quadratic) {
  ShadedBarFit out;
  if (t.size() != g.size() || t.size() < 8 || !(reach_px > 0) || !(width_px > 0) || !(sigma_px > 0) ||
      !std::isfinite(c0)) {
    return out;
  }
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(g[i])) return out;
  }
  // A grid over the middle, then a parabola through the best one's neighbours.
  constexpr double kStep = 0.02;
  const int n = static_cast<int>(std::ceil(reach_px / kStep));
  std::vector<double> ss(2 * n + 1, std::numeric_limits<double>::infinity());
  int best = 0;
  for (int i = -n; i <= n; ++i) {
    ss[i + n] = solve_at(t, g, c0 + i * kStep, width_px, sigma_px, quadratic).ss;
    if (ss[i + n] < ss[best + n]) best = i;
  }
  if (!std::isfinite(ss[best + n]) || std::abs(best) >= n) return out;
  const double l = ss[best + n - 1], c = ss[best + n], r = ss[best + n + 1], den = l - 2 * c + r;
  const double shift = den > 0 ? std::clamp(0.5 * (l - r) / den, -0.5, 0.5) : 0.0;
  out.middle = c0 + (best + shift) * kStep;
  const Solve s = solve_at(t, g, out.middle, width_px, sigma_px, quadratic);
  out.background = s.x(0);
  out.brightness = s.x(1);
  out.slope = s.x(2);
  if (quadratic) out.curvature = s.x(3);
  out.rms = std::sqrt(s.ss / static_cast<double>(t.size()));
  out.ok = std::isfinite(out.rms);
  return out;
}

}  // namespace loupe::tracking
