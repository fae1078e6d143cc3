#include "core/line2d.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "core/error.h"

namespace loupe {

Line2d Line2d::from_coefficients(double a, double b, double c) {
  if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(c)) {
    throw Error("line: coefficients must be finite");
  }
  const double n = std::hypot(a, b);
  if (n == 0.0) throw Error("line: A and B are both zero");
  return {a / n, b / n, c / n};
}

Line2d Line2d::through_points(const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
  if (!p.allFinite() || !q.allFinite()) throw Error("line through points: points must be finite");
  if (p == q) throw Error("line through points: the two points coincide");
  // direction (B, -A) = q - p.
  const Eigen::Vector2d d = q - p;
  const double n = d.norm();
  const double a = -d.y() / n, b = d.x() / n;
  return {a, b, -(a * p.x() + b * p.y())};
}

Line2d Line2d::fit_total_least_squares(const std::vector<Eigen::Vector2d>& points,
                                       const std::vector<double>& weights) {
  const std::string who = "line fit: ";
  if (!weights.empty() && weights.size() != points.size()) {
    throw Error(who + std::to_string(weights.size()) + " weights for " +
                std::to_string(points.size()) + " points");
  }
  double wsum = 0.0;
  std::size_t used = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!(w >= 0.0 && std::isfinite(w))) throw Error(who + "weights must be finite and >= 0");
    if (!points[i].allFinite()) throw Error(who + "points must be finite");
    if (w == 0.0) continue;
    ++used;
    wsum += w;
    mean += w * points[i];
  }
  if (used < 2) throw Error(who + "need at least 2 points with positive weight");
  mean /= wsum;

  // Centred scatter: centring first keeps the fit accurate far from the origin.
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  double spread = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (w == 0.0) continue;
    const Eigen::Vector2d d = points[i] - mean;
    scatter += w * d * d.transpose();
    spread = std::max(spread, d.cwiseAbs().maxCoeff());
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
  const double lo = eig.eigenvalues()[0], hi = eig.eigenvalues()[1];
  const double scale = std::max(1.0, mean.cwiseAbs().maxCoeff());
  if (!(spread > 1e-12 * scale) || !(hi > 0.0)) throw Error(who + "all points coincide");
  if (hi - lo <= 1e-12 * hi) {
    throw Error(who + "the points have no preferred direction (isotropic scatter)");
  }
  Eigen::Vector2d normal = eig.eigenvectors().col(0);
  // Orient so that angle() = atan2(-a, b) lies in (-pi/2, pi/2]: b > 0, or b == 0 and a < 0.
  if (normal.y() < 0.0 || (normal.y() == 0.0 && normal.x() > 0.0)) normal = -normal;
  normal.normalize();
  return {normal.x(), normal.y(), -normal.dot(mean)};
}

double Line2d::angle() const { return std::atan2(-a, b); }

double Line2d::signed_distance(const Eigen::Vector2d& p) const { return a * p.x() + b * p.y() + c; }

Eigen::Vector2d Line2d::project(const Eigen::Vector2d& p) const {
  return p - signed_distance(p) * normal();
}

std::optional<Eigen::Vector2d> intersection(const Line2d& l1, const Line2d& l2,
                                            double parallel_tolerance) {
  const double det = l1.a * l2.b - l2.a * l1.b;
  if (!(std::abs(det) > parallel_tolerance)) return std::nullopt;
  return Eigen::Vector2d((l1.b * l2.c - l2.b * l1.c) / det, (l2.a * l1.c - l1.a * l2.c) / det);
}

Eigen::Matrix2d view_frame_rotation(const Eigen::Vector2d& view_direction) {
  const double n = view_direction.norm();
  if (!(n > 0.0) || !std::isfinite(n)) {
    throw Error("view frame (paper 000, eq 13): the view direction must be non-zero and finite");
  }
  const double du = view_direction.x() / n, dv = view_direction.y() / n;
  Eigen::Matrix2d r;
  r << du, dv, -dv, du;
  return r;
}

Eigen::Vector2d view_frame_from_image(const Eigen::Vector2d& view_direction,
                                      const Eigen::Vector2d& uv) {
  return view_frame_rotation(view_direction) * uv;
}

Eigen::Vector2d image_from_view_frame(const Eigen::Vector2d& view_direction,
                                      const Eigen::Vector2d& uv_bar) {
  return view_frame_rotation(view_direction).transpose() * uv_bar;
}

}  // namespace loupe
