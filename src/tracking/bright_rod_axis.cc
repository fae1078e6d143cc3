#include "tracking/bright_rod_axis.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"

namespace loupe::tracking {
namespace {

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// A profile's extremum of the 2 px difference, sub-pixel by a least-squares parabola through the
// 9 samples (2 px) around it: a defocused edge's gradient peak is several px wide, and a parabola
// through the three nearest samples followed their noise (0.3 px per station at 2 grey levels).
double refine_peak(const std::vector<double>& d, std::size_t i) {
  constexpr int k = 4;
  if (i < k || i + k >= d.size()) return static_cast<double>(i);
  double s0 = 0, s1 = 0, s2 = 0, sx2 = 0, sx4 = 0;
  for (int x = -k; x <= k; ++x) {
    const double y = d[i + x];
    s0 += y;
    s1 += x * y;
    s2 += x * x * y;
    sx2 += x * x;
    sx4 += x * x * x * x;
  }
  const double n = 2 * k + 1;
  const double b = s1 / sx2, c = (s2 - sx2 / n * s0) / (sx4 - sx2 * sx2 / n);
  if (!(std::abs(c) > 1e-12)) return static_cast<double>(i);
  return static_cast<double>(i) + std::clamp(-b / (2 * c), -static_cast<double>(k), static_cast<double>(k));
}

}  // namespace

RodAxis find_bright_rod_axis(const cv::Mat& grey, const RodAxisSearch& s) {
  if (grey.type() != CV_8UC1 && grey.type() != CV_32FC1) throw Error("bright rod axis: the image must be CV_8UC1 or CV_32FC1");
  if (!(s.search_px > 0 && s.expected_width_px > 0 && s.station_spacing_px > 0 && s.width_tolerance > 0 &&
        s.width_tolerance < 1 && s.smoothing_px >= 0 && s.min_stations >= 2)) {
    throw Error("bright rod axis: sizes must be positive (width tolerance in (0, 1), at least 2 stations)");
  }
  const Eigen::Vector2d d = s.to - s.from;
  const double length = d.norm();
  if (!(length > 1.0) || !d.allFinite()) throw Error("bright rod axis: the predicted axis has no length");
  const Eigen::Vector2d along = d / length, across(-along.y(), along.x());
  RodAxis out;
  out.axis = Line2d::through_points(s.from, s.to);

  // Only the region the profiles cover is smoothed.
  const double w_max = s.expected_width_px * (1 + s.width_tolerance);
  const double reach = s.search_px + 0.5 * w_max + 3.0;
  const int pad = static_cast<int>(std::ceil(reach + 3 * s.smoothing_px)) + 2;
  const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::floor(std::min(s.from.x(), s.to.x()))) - pad,
                                          static_cast<int>(std::floor(std::min(s.from.y(), s.to.y()))) - pad),
                                cv::Point(static_cast<int>(std::ceil(std::max(s.from.x(), s.to.x()))) + pad,
                                          static_cast<int>(std::ceil(std::max(s.from.y(), s.to.y()))) + pad)) &
                       cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.area() == 0) {
    out.failure = "the predicted axis lies outside the image";
    return out;
  }
  cv::Mat roi;
  grey(box).convertTo(roi, CV_32F);
  if (s.smoothing_px > 0) cv::GaussianBlur(roi, roi, cv::Size(0, 0), s.smoothing_px);
  auto at = [&](const Eigen::Vector2d& p) {
    const double x = p.x() - box.x, y = p.y() - box.y;
    const int u = static_cast<int>(std::floor(x)), v = static_cast<int>(std::floor(y));
    if (u < 0 || v < 0 || u + 1 >= roi.cols || v + 1 >= roi.rows) return std::nan("");
    const double fu = x - u, fv = y - v;
    auto g = [&](int a, int b) { return static_cast<double>(roi.at<float>(b, a)); };
    return (1 - fv) * ((1 - fu) * g(u, v) + fu * g(u + 1, v)) + fv * ((1 - fu) * g(u, v + 1) + fu * g(u + 1, v + 1));
  };

  const double w_min = s.expected_width_px * (1 - s.width_tolerance);
  constexpr double kStep = 0.5;  // profile sampling (px)
  out.stations = std::max(1, static_cast<int>(length / s.station_spacing_px));
  std::vector<double> positions, mids, widths;
  for (int k = 0; k < out.stations; ++k) {
    const double sk = length * (k + 0.5) / out.stations;
    const Eigen::Vector2d c = s.from + sk * along;
    std::vector<double> g;
    for (double t = -reach; t <= reach + 1e-9; t += kStep) g.push_back(at(c + t * across));
    // The change over 2 px (4 samples), centred on each sample.
    std::vector<double> diff(g.size(), 0.0);
    for (std::size_t i = 2; i + 2 < g.size(); ++i) {
      const double v = g[i + 2] - g[i - 2];
      diff[i] = std::isfinite(v) ? v : 0.0;
    }
    std::vector<std::size_t> rises, falls;
    for (std::size_t i = 1; i + 1 < diff.size(); ++i) {
      if (diff[i] >= s.min_step && diff[i] >= diff[i - 1] && diff[i] > diff[i + 1]) rises.push_back(i);
      if (-diff[i] >= s.min_step && diff[i] <= diff[i - 1] && diff[i] < diff[i + 1]) falls.push_back(i);
    }
    // The strongest rise-then-fall pair a rod's width apart, centred within the search.
    double best = 0, best_mid = 0, best_width = 0;
    for (std::size_t r : rises) {
      for (std::size_t f : falls) {
        if (f <= r) continue;
        const double tr = -reach + kStep * refine_peak(diff, r), tf = -reach + kStep * refine_peak(diff, f);
        const double width = tf - tr, mid = 0.5 * (tr + tf);
        if (width < w_min || width > w_max || std::abs(mid) > s.search_px) continue;
        const double strength = diff[r] - diff[f];
        if (strength > best) {
          best = strength;
          best_mid = mid;
          best_width = width;
        }
      }
    }
    if (best > 0) {
      positions.push_back(sk);
      mids.push_back(best_mid);
      widths.push_back(best_width);
    }
  }
  if (static_cast<int>(mids.size()) < s.min_stations) {
    out.failure = "only " + std::to_string(mids.size()) + " of " + std::to_string(out.stations) +
                  " stations see a bright rod of about " + std::to_string(s.expected_width_px) + " px";
    return out;
  }
  // Theil-Sen (median of the pairwise slopes): the midpoints' line, robust to stations that
  // caught something else; then a total-least-squares line through those within 1.5 px of it.
  std::vector<double> slopes;
  for (std::size_t i = 0; i < mids.size(); ++i) {
    for (std::size_t j = i + 1; j < mids.size(); ++j) {
      if (positions[j] - positions[i] > 1e-9) slopes.push_back((mids[j] - mids[i]) / (positions[j] - positions[i]));
    }
  }
  const double slope = median(slopes);
  std::vector<double> intercepts;
  for (std::size_t i = 0; i < mids.size(); ++i) intercepts.push_back(mids[i] - slope * positions[i]);
  const double intercept = median(intercepts);
  std::vector<Eigen::Vector2d> points;
  std::vector<double> used_widths;
  for (std::size_t i = 0; i < mids.size(); ++i) {
    if (std::abs(mids[i] - (intercept + slope * positions[i])) <= 1.5) {
      points.push_back(s.from + positions[i] * along + mids[i] * across);
      used_widths.push_back(widths[i]);
    }
  }
  if (static_cast<int>(points.size()) < s.min_stations) {
    out.failure = "the stations disagree: " + std::to_string(points.size()) + " of " + std::to_string(mids.size()) +
                  " lie on one line";
    return out;
  }
  Line2d axis = Line2d::fit_total_least_squares(points);
  if (axis.direction().dot(along) < 0) axis = axis.flipped();
  double ss = 0;
  for (const auto& p : points) ss += std::pow(axis.signed_distance(p), 2);
  out.axis = axis;
  out.width_px = median(used_widths);
  out.rms_px = std::sqrt(ss / static_cast<double>(points.size()));
  out.used = static_cast<int>(points.size());
  return out;
}

}  // namespace loupe::tracking
