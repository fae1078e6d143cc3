#include "tracking/bright_rod_end.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"

namespace loupe::tracking {
namespace {

// Bilinear value of a CV_32FC1 image (0 outside it).
double value_at(const cv::Mat& image, const Eigen::Vector2d& p) {
  const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
  if (x < 0 || y < 0 || x + 1 >= image.cols || y + 1 >= image.rows) return 0.0;
  const double fx = p.x() - x, fy = p.y() - y;
  auto g = [&](int xx, int yy) { return static_cast<double>(image.at<float>(yy, xx)); };
  return (1 - fy) * ((1 - fx) * g(x, y) + fx * g(x + 1, y)) + fy * ((1 - fx) * g(x, y + 1) + fx * g(x + 1, y + 1));
}

}  // namespace

RodEnd find_bright_rod_end(const cv::Mat& grey, const Line2d& axis, const RodEndSearch& search) {
  if (grey.type() != CV_8UC1) throw Error("rod end: the image must be 8-bit grey");
  if (!(search.search_px > 0) || !(search.min_step > 0) || !(search.smoothing_px >= 0)) {
    throw Error("rod end: search_px and min_step must be > 0, smoothing_px >= 0");
  }
  const Eigen::Vector2d along = axis.direction();
  const Eigen::Vector2d start = axis.project(search.around);
  const double m = search.search_px;
  // Only the stretch searched is smoothed (with a margin wider than the kernel, so that it reads
  // as the whole frame smoothed would), and in floating point: smoothed back into 8 bits, a soft
  // end's fall flattens into steps of one grey level, and its peak moved by up to 0.25 px with
  // the end's place in the pixel.
  const Eigen::Vector2d a = start - m * along, b = start + m * along;
  const int margin = static_cast<int>(std::ceil(4 * search.smoothing_px)) + 3;
  const cv::Rect wanted(cv::Point(static_cast<int>(std::floor(std::min(a.x(), b.x()))) - margin,
                                  static_cast<int>(std::floor(std::min(a.y(), b.y()))) - margin),
                        cv::Point(static_cast<int>(std::ceil(std::max(a.x(), b.x()))) + margin + 1,
                                  static_cast<int>(std::ceil(std::max(a.y(), b.y()))) + margin + 1));
  const cv::Rect roi = wanted & cv::Rect(0, 0, grey.cols, grey.rows);
  RodEnd out;
  if (roi.width < 2 || roi.height < 2) {
    out.failure = "the search along the axis lies outside the image";
    return out;
  }
  cv::Mat smooth;
  grey(roi).convertTo(smooth, CV_32F);
  if (search.smoothing_px > 0) cv::GaussianBlur(smooth, smooth, cv::Size(0, 0), search.smoothing_px);
  const Eigen::Vector2d origin(roi.x, roi.y);
  std::vector<double> g;
  for (double t = -m; t <= m; t += 0.5) g.push_back(value_at(smooth, start + t * along - origin));
  // The fall over 2 px (samples every 0.5 px), sub-pixel by a parabola through its peak.
  auto fall = [&](std::size_t i) { return i >= 2 && i + 2 < g.size() ? g[i - 2] - g[i + 2] : 0.0; };
  double best_t = 0;
  for (std::size_t i = 2; i + 2 < g.size(); ++i) {
    const double d = fall(i);
    if (d > out.step) {
      out.step = d;
      const double dm = fall(i - 1), dp = fall(i + 1), den = dm - 2 * d + dp;
      const double shift = std::abs(den) > 1e-9 ? std::clamp(0.5 * (dm - dp) / den, -0.5, 0.5) : 0.0;
      best_t = -m + 0.5 * (static_cast<double>(i) + shift);
    }
  }
  if (out.step < search.min_step) {
    out.failure = "no fall of brightness along the axis (strongest " + std::to_string(out.step) + " grey levels, need " +
                  std::to_string(search.min_step) + ")";
    return out;
  }
  out.end_px = start + best_t * along;
  return out;
}

}  // namespace loupe::tracking
