#include "tracking/profile_edge_search.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"
#include "core/line2d.h"

namespace loupe::tracking {

std::optional<std::array<Eigen::Vector2d, 2>> search_profile_edge(const cv::Mat& smooth, const Eigen::Vector2d& p,
                                                                  const Eigen::Vector2d& q, double max_offset_px,
                                                                  double min_step, std::string& why, int half_baseline_px) {
  if (half_baseline_px < 1) throw Error("search_profile_edge: half_baseline_px must be >= 1");
  if (smooth.type() != CV_32FC1) throw Error("search_profile_edge: expected a CV_32FC1 image");
  if (!p.allFinite() || !q.allFinite() || (q - p).norm() < 1.0) {
    why = "the predicted segment is shorter than 1 px";
    return std::nullopt;
  }
  const Eigen::Vector2d d = (q - p).normalized(), n(-d.y(), d.x());
  const double length = (q - p).norm();
  const int stations = std::clamp(static_cast<int>(length / 6.0), 8, 300);
  auto at = [&](const Eigen::Vector2d& x) {
    const int u = static_cast<int>(std::floor(x.x())), v = static_cast<int>(std::floor(x.y()));
    if (u < 0 || v < 0 || u + 1 >= smooth.cols || v + 1 >= smooth.rows) return std::nan("");
    const double fu = x.x() - u, fv = x.y() - v;
    auto g = [&](int a, int b) { return static_cast<double>(smooth.at<float>(b, a)); };
    return (1 - fv) * ((1 - fu) * g(u, v) + fu * g(u + 1, v)) + fv * ((1 - fu) * g(u, v + 1) + fu * g(u + 1, v + 1));
  };
  std::vector<double> offsets, steps;
  std::vector<Eigen::Vector2d> centres;
  for (int k = 0; k < stations; ++k) {
    const Eigen::Vector2d c = p + (length * (k + 0.5) / stations) * d;
    const int h = half_baseline_px;
    std::vector<double> g;
    for (double t = -max_offset_px - h; t <= max_offset_px + h + 1e-9; t += 1.0) g.push_back(at(c + t * n));
    const auto hs = static_cast<std::size_t>(h);
    auto grad = [&](std::size_t i) { return i >= hs && i + hs < g.size() ? std::abs(g[i + hs] - g[i - hs]) : 0.0; };
    double best = 0;
    std::size_t bi = 0;
    for (std::size_t i = hs; i + hs < g.size(); ++i) {
      const double s = grad(i);
      if (std::isfinite(s) && s > best) {
        best = s;
        bi = i;
      }
    }
    if (bi == 0 || best < min_step) continue;
    // Sub-pixel: a parabola through the gradient's peak and its neighbours.
    const double gm = grad(bi - 1), g0 = grad(bi), gp = grad(bi + 1), den = gm - 2 * g0 + gp;
    const double shift = std::isfinite(den) && std::abs(den) > 1e-12 ? std::clamp(0.5 * (gm - gp) / den, -0.5, 0.5) : 0.0;
    offsets.push_back(-max_offset_px - h + static_cast<double>(bi) + shift);
    steps.push_back(best);
    centres.push_back(c);
  }
  if (offsets.size() < 8) {
    why = "only " + std::to_string(offsets.size()) + " of " + std::to_string(stations) + " stations see an edge";
    return std::nullopt;
  }
  std::vector<double> sorted = offsets;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::vector<Eigen::Vector2d> points;
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    if (std::abs(offsets[i] - median) <= 3.0) points.push_back(centres[i] + offsets[i] * n);
  }
  if (points.size() < 8) {
    why = "the stations disagree (" + std::to_string(points.size()) + " near the median offset)";
    return std::nullopt;
  }
  Line2d line = Line2d::fit_total_least_squares(points);
  std::vector<Eigen::Vector2d> inliers;
  for (const auto& x : points) {
    if (std::abs(line.signed_distance(x)) <= 1.0) inliers.push_back(x);
  }
  if (inliers.size() < 8) {
    why = "too few stations on one line";
    return std::nullopt;
  }
  line = Line2d::fit_total_least_squares(inliers);
  return std::array<Eigen::Vector2d, 2>{line.project(inliers.front()), line.project(inliers.back())};
}


cv::Mat smoothed_for_edge_search(const cv::Mat& grey, double blur_px) {
  if (grey.empty() || grey.channels() != 1) throw Error("edge search: expected a single-channel grey image");
  cv::Mat smooth;
  grey.convertTo(smooth, CV_32F);
  if (blur_px > 0) cv::GaussianBlur(smooth, smooth, cv::Size(0, 0), blur_px);
  return smooth;
}

}  // namespace loupe::tracking
