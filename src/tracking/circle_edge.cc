#include "tracking/circle_edge.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "core/error.h"
#include "tracking/edge_refinement.h"
#include "tracking/line_extractor.h"

namespace loupe::tracking {
namespace {

// Bilinear sample of a CV_32F image at image pixel p (field origin subtracted); nullopt outside.
std::optional<double> sample(const cv::Mat& m, const cv::Point& origin, const Eigen::Vector2d& p) {
  const double x = p.x() - origin.x, y = p.y() - origin.y;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) return std::nullopt;
  const double fx = x - x0, fy = y - y0;
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

double median_of(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Approximate distance of p from the ellipse (its radial offset along the ray from the centre).
double radial_residual(const cv::RotatedRect& e, const Eigen::Vector2d& p) {
  const double a = 0.5 * e.size.width, b = 0.5 * e.size.height, t = e.angle * std::numbers::pi / 180.0;
  const Eigen::Vector2d d = p - Eigen::Vector2d(e.center.x, e.center.y);
  const double u = std::cos(t) * d.x() + std::sin(t) * d.y(), v = -std::sin(t) * d.x() + std::cos(t) * d.y();
  const double rho = std::sqrt(u * u / (a * a) + v * v / (b * b));
  return rho > 0.0 ? d.norm() * (1.0 - 1.0 / rho) : -std::min(a, b);
}

}  // namespace

void CircleEdgeOptions::check() const {
  const std::string who = "circle edge options: ";
  if (rays < 8) throw Error(who + "rays must be >= 8");
  if (!(min_gradient >= 0.0)) throw Error(who + "min_gradient must be >= 0");
  if (!(outlier_threshold > 0.0 && min_outlier_px >= 0.0)) throw Error(who + "outlier thresholds must be > 0");
  if (!(min_coverage > 0.0 && min_coverage <= 1.0)) throw Error(who + "min_coverage must be in (0, 1]");
}

CircleEdge extract_circle_edge(const cv::Mat& image, const EllipseSearch& search, const CircleEdgeOptions& options) {
  const std::string who = "circle edge";
  options.check();
  const cv::Mat grey = to_grey8(image, who);
  if (!(search.semi_major_px > 0.0 && search.semi_minor_px > 0.0) || !search.centre.allFinite() ||
      !std::isfinite(search.angle_rad) || !std::isfinite(search.semi_major_px) || !std::isfinite(search.semi_minor_px)) {
    throw Error(who + ": the predicted ellipse needs a finite centre and semi-axes > 0");
  }
  if (!(search.search_px > 0.0)) throw Error(who + ": search_px must be > 0");
  if (search.polarity < -1 || search.polarity > 1) throw Error(who + ": polarity must be -1, 0 or +1");
  CircleEdge out;
  const double reach = std::max(search.semi_major_px, search.semi_minor_px) + search.search_px + 3.0;
  const cv::Rect box(static_cast<int>(std::floor(search.centre.x() - reach)),
                     static_cast<int>(std::floor(search.centre.y() - reach)), static_cast<int>(2 * reach) + 2,
                     static_cast<int>(2 * reach) + 2);
  if ((box & cv::Rect(0, 0, grey.cols, grey.rows)).empty()) {
    out.failure = "the predicted rim lies outside the image";
    return out;
  }
  const GradientField g = make_gradient_field(grey, box);

  const double ct = std::cos(search.angle_rad), st = std::sin(search.angle_rad);
  std::vector<Eigen::Vector2d> points;
  const double step = 0.5;
  for (int k = 0; k < options.rays; ++k) {
    // The ray through the predicted ellipse's point at parameter angle phi.
    const double phi = 2.0 * std::numbers::pi * k / options.rays;
    const double ex = search.semi_major_px * std::cos(phi), ey = search.semi_minor_px * std::sin(phi);
    const Eigen::Vector2d rim = search.centre + Eigen::Vector2d(ct * ex - st * ey, st * ex + ct * ey);
    const Eigen::Vector2d dir = (rim - search.centre).normalized();
    const double r0 = (rim - search.centre).norm();
    const int n = static_cast<int>(std::floor(2.0 * search.search_px / step)) + 1;
    std::vector<double> prof(static_cast<std::size_t>(n), 0.0);
    bool inside = true;
    for (int i = 0; i < n && inside; ++i) {
      const Eigen::Vector2d q = search.centre + (r0 - search.search_px + i * step) * dir;
      const auto gx = sample(g.gx, g.origin, q), gy = sample(g.gy, g.origin, q);
      if (!gx || !gy) {
        inside = false;
        break;
      }
      const double along = *gx * dir.x() + *gy * dir.y();  // > 0: brighter outward
      prof[static_cast<std::size_t>(i)] = search.polarity == 0 ? std::abs(along) : along * search.polarity;
    }
    if (!inside) continue;
    const auto peak = std::max_element(prof.begin() + 1, prof.end() - 1);
    const std::size_t i = static_cast<std::size_t>(peak - prof.begin());
    if (*peak < options.min_gradient) continue;
    const double ym = prof[i - 1], y0 = prof[i], yp = prof[i + 1];
    const double den = ym - 2.0 * y0 + yp;
    const double frac = den < 0.0 ? std::clamp(0.5 * (ym - yp) / den, -0.5, 0.5) : 0.0;
    const double r = r0 - search.search_px + (static_cast<double>(i) + frac) * step;
    points.push_back(search.centre + r * dir);
  }
  if (static_cast<double>(points.size()) < options.min_coverage * options.rays || points.size() < 6) {
    out.failure = "only " + std::to_string(points.size()) + " of " + std::to_string(options.rays) +
                  " rays found a rim edge within " + std::to_string(search.search_px) + " px of the prediction";
    return out;
  }

  // Direct ellipse fit, twice with rejection of points off it.
  std::vector<Eigen::Vector2d> kept = points;
  cv::RotatedRect e;
  for (int round = 0; round < 3; ++round) {
    std::vector<cv::Point2f> pts;
    for (const auto& p : kept) pts.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    // Fit in coordinates relative to the predicted centre (float precision).
    for (auto& p : pts) p -= cv::Point2f(static_cast<float>(search.centre.x()), static_cast<float>(search.centre.y()));
    e = cv::fitEllipseDirect(pts);
    e.center += cv::Point2f(static_cast<float>(search.centre.x()), static_cast<float>(search.centre.y()));
    if (!(e.size.width > 0 && e.size.height > 0) || !std::isfinite(e.center.x)) {
      out.failure = "the ellipse fit failed";
      return out;
    }
    if (round == 2) break;
    std::vector<double> res;
    for (const auto& p : points) res.push_back(std::abs(radial_residual(e, p)));
    const double sigma = 1.4826 * median_of(res);
    const double limit = std::max(options.outlier_threshold * sigma, options.min_outlier_px);
    kept.clear();
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (res[i] <= limit) kept.push_back(points[i]);
    }
    if (kept.size() < 6) {
      out.failure = "fewer than 6 rim points agree on one ellipse";
      return out;
    }
  }
  double ss = 0.0;
  for (const auto& p : kept) ss += std::pow(radial_residual(e, p), 2);
  // cv::RotatedRect: width along `angle` (deg), height across it; report the major axis.
  double a = 0.5 * e.size.width, b = 0.5 * e.size.height, t = e.angle * std::numbers::pi / 180.0;
  if (b > a) std::swap(a, b), t += std::numbers::pi / 2;
  out.centre = {e.center.x, e.center.y};
  out.semi_major_px = a;
  out.semi_minor_px = b;
  out.angle_rad = angle_mod_pi(t);
  out.points = static_cast<int>(kept.size());
  out.rms_residual_px = std::sqrt(ss / kept.size());
  out.coverage = static_cast<double>(kept.size()) / options.rays;
  out.confidence = std::clamp(out.coverage / (1.0 + out.rms_residual_px * out.rms_residual_px), 0.0, 1.0);
  if (out.coverage < options.min_coverage) {
    out.failure = "only " + std::to_string(kept.size()) + " of " + std::to_string(options.rays) +
                  " rays agree on one ellipse";
  }
  return out;
}

}  // namespace loupe::tracking
