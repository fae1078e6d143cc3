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
  // A grid over the edge (and the blur), then parabolas through the best's neighbours: over the
  // blur first (each sigma's best edge), then over the edge at that blur. A blur left on its
  // 0.1 px grid moved the peg's edge fitted with it by 0.4 px between neighbouring sigmas.
  constexpr double kEdgeStep = 0.02, kSigmaStep = 0.1;
  const int na = static_cast<int>(std::ceil(reach_px / kEdgeStep));
  std::vector<double> sigmas;
  if (sigma > 0) {
    sigmas = {sigma};
  } else {
    for (double s = 0.3; s <= 4.0 + 1e-9; s += kSigmaStep) sigmas.push_back(s);
  }
  auto parabola_shift = [](double l, double c, double r) {
    const double den = l - 2 * c + r;
    return den > 0 ? std::clamp(0.5 * (l - r) / den, -0.5, 0.5) : 0.0;
  };
  // The edge's grid at one blur: the best index (from -na) and the row of sums of squares.
  auto edge_grid = [&](double s, std::vector<double>& row) {
    row.assign(2 * na + 1, std::numeric_limits<double>::infinity());
    int best = 0;
    for (int i = -na; i <= na; ++i) {
      row[i + na] = solve_at(t, g, a0 + i * kEdgeStep, s).ss;
      if (row[i + na] < row[best + na]) best = i;
    }
    return best;
  };
  std::vector<double> row, best_row, sigma_ss(sigmas.size());
  std::size_t best_k = 0;
  int best_i = 0;
  for (std::size_t k = 0; k < sigmas.size(); ++k) {
    const int i = edge_grid(sigmas[k], row);
    sigma_ss[k] = row[i + na];
    if (k == 0 || sigma_ss[k] < sigma_ss[best_k]) best_k = k, best_i = i, best_row = row;
  }
  if (!std::isfinite(sigma_ss[best_k])) return out;
  double best_sigma = sigmas[best_k];
  if (best_k > 0 && best_k + 1 < sigmas.size()) {
    best_sigma += kSigmaStep * parabola_shift(sigma_ss[best_k - 1], sigma_ss[best_k], sigma_ss[best_k + 1]);
    best_i = edge_grid(best_sigma, best_row);
  }
  if (!std::isfinite(best_row[best_i + na]) || std::abs(best_i) >= na) return out;
  const double shift = parabola_shift(best_row[best_i + na - 1], best_row[best_i + na], best_row[best_i + na + 1]);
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
