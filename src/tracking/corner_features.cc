#include "tracking/corner_features.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace loupe::tracking {

Corner corner_from_lines(const ExtractedLine& l1, const ExtractedLine& l2, double min_angle_rad) {
  Corner c;
  const double sine = std::abs(l1.line.a * l2.line.b - l2.line.a * l1.line.b);
  const auto p = intersection(l1.line, l2.line, std::sin(min_angle_rad));
  if (!p) {
    c.failure = "the two lines are within " + std::to_string(min_angle_rad * 180.0 / std::numbers::pi) +
                " deg of parallel";
    return c;
  }
  c.point = *p;
  c.confidence = std::min(l1.confidence, l2.confidence) * sine;
  return c;
}

void PolygonCornerOptions::check() const {
  const std::string who = "polygon corner options: ";
  if (!(side_band_px > 0.0)) throw Error(who + "side_band_px must be > 0");
  if (!(corner_margin_px >= 0.0)) throw Error(who + "corner_margin_px must be >= 0");
  if (!(angle_tolerance_rad > 0.0 && angle_tolerance_rad < std::numbers::pi / 2)) {
    throw Error(who + "angle_tolerance_rad must be in (0, 90) deg");
  }
  if (!(min_corner_angle_rad > 0.0)) throw Error(who + "min_corner_angle_rad must be > 0");
  lines.check();
}

int PolygonCorners::found() const {
  return static_cast<int>(std::count_if(corners.begin(), corners.end(), [](const Corner& c) { return c.ok(); }));
}

PolygonCorners extract_polygon_corners(const cv::Mat& image, const std::vector<Eigen::Vector2d>& predicted,
                                       bool closed, const PolygonCornerOptions& options) {
  const std::string who = "polygon corners";
  options.check();
  const std::size_t n = predicted.size();
  if (n < (closed ? 3u : 2u)) throw Error(who + ": need at least " + std::string(closed ? "3" : "2") + " vertices");
  for (const auto& p : predicted) {
    if (!p.allFinite()) throw Error(who + ": predicted vertices must be finite");
  }
  const cv::Mat grey = to_grey8(image, who);
  const cv::Rect all(0, 0, grey.cols, grey.rows);
  PolygonCorners out;
  out.closed = closed;
  const std::size_t n_sides = closed ? n : n - 1;
  std::vector<const ExtractedLine*> side_line(n_sides, nullptr);
  for (std::size_t i = 0; i < n_sides; ++i) {
    const Eigen::Vector2d a = predicted[i], b = predicted[(i + 1) % n];
    const double length = (b - a).norm();
    LineExtraction found;
    if (length <= 2.0 * options.corner_margin_px + options.lines.min_length_px) {
      found.failure = "side " + std::to_string(i) + " is too short (" + std::to_string(length) + " px) to measure";
      out.sides.push_back(found);
      continue;
    }
    const Eigen::Vector2d e = (b - a) / length;
    const Eigen::Vector2d q1 = a + options.corner_margin_px * e, q2 = b - options.corner_margin_px * e;
    const Eigen::Vector2d nrm(-e.y(), e.x());
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const Eigen::Vector2d& q : {q1, q2}) {
      for (const double s : {-1.0, 1.0}) {
        const Eigen::Vector2d r = q + s * options.side_band_px * nrm;
        x0 = std::min(x0, r.x()), y0 = std::min(y0, r.y()), x1 = std::max(x1, r.x()), y1 = std::max(y1, r.y());
      }
    }
    LineSearch search;
    search.roi = cv::Rect(cv::Point(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0))),
                          cv::Point(static_cast<int>(std::ceil(x1)) + 1, static_cast<int>(std::ceil(y1)) + 1)) & all;
    search.expected_line = Line2d::through_points(a, b);
    search.expected_angle_rad = search.expected_line->angle();
    search.angle_tolerance_rad = options.angle_tolerance_rad;
    search.max_offset_px = options.side_band_px;
    search.max_lines = 1;
    if (search.roi.empty()) {
      found.failure = "side " + std::to_string(i) + " lies outside the image";
    } else {
      found = extract_lines(grey, search, options.lines);
      if (!found.ok()) found.failure = "side " + std::to_string(i) + ": " + found.failure;
    }
    out.sides.push_back(found);
  }
  for (std::size_t i = 0; i < n_sides; ++i) {
    if (out.sides[i].ok()) side_line[i] = &out.sides[i].lines[0];
  }
  for (std::size_t v = 0; v < n; ++v) {
    Corner c;
    if (!closed && (v == 0 || v == n - 1)) {
      c.failure = "an end of the open chain";
    } else {
      const std::size_t before = (v + n_sides - 1) % n_sides, after = v % n_sides;
      if (side_line[before] == nullptr || side_line[after] == nullptr) {
        c.failure = side_line[before] == nullptr ? out.sides[before].failure : out.sides[after].failure;
      } else {
        c = corner_from_lines(*side_line[before], *side_line[after], options.min_corner_angle_rad);
      }
    }
    out.corners.push_back(c);
  }
  return out;
}

}  // namespace loupe::tracking
