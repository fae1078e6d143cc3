#include "tracking/shaded_edge_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace loupe::tracking {
namespace {

struct Solve {
  double ss = std::numeric_limits<double>::infinity();
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
};

// The linear least squares for (bg, p, q) at edge a and blur sigma.
Solve solve_at(const std::vector<double>& t, const std::vector<double>& g, double a, double sigma) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> rows(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double z = (a - t[i]) / sigma;
    const double cdf = 0.5 * std::erfc(-z / std::sqrt(2.0)), pdf = std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI);
    rows[i] = Eigen::Vector3d(1.0, cdf, sigma * (z * cdf + pdf));
    ata += rows[i] * rows[i].transpose();
    atb += rows[i] * g[i];
  }
  Solve s;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
  if (ldlt.info() != Eigen::Success) return s;
  s.x = ldlt.solve(atb);
  if (!s.x.allFinite()) return s;
  s.ss = 0;
  for (std::size_t i = 0; i < t.size(); ++i) s.ss += std::pow(rows[i].dot(s.x) - g[i], 2);
  return s;
}

}  // namespace

ShadedEdgeFit fit_shaded_edge(const std::vector<double>& t, const std::vector<double>& g, double a0, double reach_px,
                              double sigma) {
  ShadedEdgeFit out;
  if (t.size() != g.size() || t.size() < 8 || !(reach_px > 0) || !std::isfinite(a0)) return out;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(g[i])) return out;
  }
  // A grid over the edge (and the blur), then a parabola through the best edge's neighbours.
  constexpr double kEdgeStep = 0.02;
  const int na = static_cast<int>(std::ceil(reach_px / kEdgeStep));
  std::vector<double> sigmas;
  if (sigma > 0) {
    sigmas = {sigma};
  } else {
    for (double s = 0.3; s <= 4.0 + 1e-9; s += 0.1) sigmas.push_back(s);
  }
  double best_ss = std::numeric_limits<double>::infinity(), best_sigma = 0;
  int best_i = 0;
  std::vector<double> best_row;
  for (double s : sigmas) {
    std::vector<double> row(2 * na + 1);
    for (int i = -na; i <= na; ++i) row[i + na] = solve_at(t, g, a0 + i * kEdgeStep, s).ss;
    for (int i = 0; i <= 2 * na; ++i) {
      if (row[i] < best_ss) {
        best_ss = row[i];
        best_sigma = s;
        best_i = i - na;
        best_row = row;
      }
    }
  }
  if (!std::isfinite(best_ss) || std::abs(best_i) >= na) return out;
  const double l = best_row[best_i + na - 1], c = best_row[best_i + na], r = best_row[best_i + na + 1];
  const double den = l - 2 * c + r;
  const double shift = den > 0 ? std::clamp(0.5 * (l - r) / den, -0.5, 0.5) : 0.0;
  out.edge = a0 + (best_i + shift) * kEdgeStep;
  out.sigma = best_sigma;
  const Solve s = solve_at(t, g, out.edge, best_sigma);
  out.background = s.x(0);
  out.step = s.x(1);
  out.slope = s.x(2);
  out.rms = std::sqrt(s.ss / static_cast<double>(t.size()));
  out.ok = std::isfinite(out.rms);
  return out;
}

}  // namespace loupe::tracking
