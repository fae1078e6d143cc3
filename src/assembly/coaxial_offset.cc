#include "assembly/coaxial_offset.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"

namespace loupe::assembly {
namespace {

// One sigma of a fitted line's offset at a point `from_centre_px` along it from the middle of the
// stretch it was fitted on (stations spread evenly over `length_px`): the scatter of the
// stations, over their number, grown by the lever of extrapolating.
double line_sigma_px(const tracking::RodAxis& a, double length_px, double from_centre_px) {
  const double n = std::max(1, a.used);
  const double spread = std::max(length_px * length_px / 12.0, 1.0);
  return a.rms_px * std::sqrt(1.0 / n + from_centre_px * from_centre_px / (n * spread));
}

// A cylinder's silhouette on one side of its measured axis: at stations every 2 px along the
// axis, the steepest fall of brightness outwards within +-window_px of axis + side * radius_px (on
// the image smoothed by 1 px), sub-pixel by a parabola fitted to the 9 samples (2 px) about it;
// a line through the stations within 1 px of their median offset. Returns the line's signed
// offset from the axis at `at` along `n` (px), or NaN when fewer than 8 stations agree.
double silhouette_offset_px(const cv::Mat& grey, const Line2d& axis, const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                            const Eigen::Vector2d& n, double side, double radius_px, double window_px, double min_step,
                            const Eigen::Vector2d& at, int& used) {
  used = 0;
  const Eigen::Vector2d a = axis.project(from), b = axis.project(to);
  const double length = (b - a).norm();
  if (!(length > 4)) return std::nan("");
  const Eigen::Vector2d along = (b - a) / length, out = side * n;
  const double reach = radius_px + window_px + 4;
  const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::floor(std::min(a.x(), b.x()) - reach)),
                                          static_cast<int>(std::floor(std::min(a.y(), b.y()) - reach))),
                                cv::Point(static_cast<int>(std::ceil(std::max(a.x(), b.x()) + reach)),
                                          static_cast<int>(std::ceil(std::max(a.y(), b.y()) + reach)))) &
                       cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.area() == 0) return std::nan("");
  cv::Mat roi;
  grey(box).convertTo(roi, CV_32F);
  cv::GaussianBlur(roi, roi, cv::Size(0, 0), 1.0);
  auto g = [&](const Eigen::Vector2d& p) {
    const double x = p.x() - box.x, y = p.y() - box.y;
    const int u = static_cast<int>(std::floor(x)), v = static_cast<int>(std::floor(y));
    if (u < 0 || v < 0 || u + 1 >= roi.cols || v + 1 >= roi.rows) return std::nan("");
    const double fu = x - u, fv = y - v;
    auto px = [&](int i, int j) { return static_cast<double>(roi.at<float>(j, i)); };
    return (1 - fv) * ((1 - fu) * px(u, v) + fu * px(u + 1, v)) + fv * ((1 - fu) * px(u, v + 1) + fu * px(u + 1, v + 1));
  };
  constexpr double kStep = 0.25;
  std::vector<Eigen::Vector2d> points;
  std::vector<double> offsets;
  for (double sk = 1.0; sk < length - 1.0; sk += 2.0) {
    const Eigen::Vector2d c = a + sk * along;
    // The fall outwards over 2 px (8 samples), at each sample of the window.
    std::vector<double> fall;
    for (double t = radius_px - window_px; t <= radius_px + window_px + 1e-9; t += kStep) {
      fall.push_back(g(c + (t - 1.0) * out) - g(c + (t + 1.0) * out));
    }
    std::size_t best = 0;
    for (std::size_t i = 0; i < fall.size(); ++i) {
      if (std::isfinite(fall[i]) && (!std::isfinite(fall[best]) || fall[i] > fall[best])) best = i;
    }
    if (!std::isfinite(fall[best]) || fall[best] < min_step || best < 4 || best + 4 >= fall.size()) continue;
    // Least-squares parabola through the 9 samples about the peak.
    double s0 = 0, s1 = 0, s2 = 0, sx2 = 0, sx4 = 0;
    for (int x = -4; x <= 4; ++x) {
      const double y = fall[best + x];
      s0 += y, s1 += x * y, s2 += x * x * y, sx2 += x * x, sx4 += x * x * x * x;
    }
    const double b1 = s1 / sx2, c2 = (s2 - sx2 / 9.0 * s0) / (sx4 - sx2 * sx2 / 9.0);
    const double shift = std::abs(c2) > 1e-12 ? std::clamp(-b1 / (2 * c2), -4.0, 4.0) : 0.0;
    const double t = radius_px - window_px + kStep * (static_cast<double>(best) + shift);
    points.push_back(c + t * out);
    offsets.push_back(t);
  }
  if (offsets.size() < 8) return std::nan("");
  std::vector<double> sorted = offsets;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  std::vector<Eigen::Vector2d> kept;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (std::abs(offsets[i] - median) <= 1.0) kept.push_back(points[i]);
  }
  if (kept.size() < 8) return std::nan("");
  used = static_cast<int>(kept.size());
  const Line2d edge = Line2d::fit_total_least_squares(kept);
  // The edge line's offset from the axis at `at`, along n.
  const Eigen::Vector2d on_axis = axis.project(at);
  const double cos_en = edge.normal().dot(n);
  if (!(std::abs(cos_en) > 0.9)) return std::nan("");
  return -edge.signed_distance(on_axis) / cos_en;
}

}  // namespace

CoaxialOffset measure_coaxial_offset(const cv::Mat& grey, const CoaxialOffsetSearch& s) {
  if (!s.camera.is_pinhole()) throw Error("coaxial offset: camera '" + s.camera.name + "' is not a pinhole camera");
  for (const Eigen::Vector3d* v : {&s.hole_axis, &s.peg_axis, &s.across}) {
    if (!v->allFinite() || std::abs(v->norm() - 1.0) > 1e-6) throw Error("coaxial offset: directions must be unit vectors");
  }
  const Camera& cam = s.camera;
  CoaxialOffset out;
  auto expected_width = [&](const Eigen::Vector3d& p, double r) { return 2 * r * cam.pinhole().fx / (cam.cam_from_world * p).z(); };

  // The rod's axis over its stretch behind the face.
  const Eigen::Vector2d rod_a = cam.project(s.hole_centre + s.rod_from_mm * s.hole_axis),
                        rod_b = cam.project(s.hole_centre + s.rod_to_mm * s.hole_axis), face = cam.project(s.hole_centre);
  const Eigen::Vector2d peg_a = cam.project(s.peg_tip - s.peg_from_mm * s.peg_axis),
                        peg_b = cam.project(s.peg_tip - s.peg_to_mm * s.peg_axis);
  if (!(rod_a.allFinite() && rod_b.allFinite() && face.allFinite() && peg_a.allFinite() && peg_b.allFinite())) {
    out.failure = "the rod or the peg is outside " + cam.name + "'s view";
    return out;
  }
  if (!((cam.project(s.hole_centre + 1e-3 * s.across) - face).norm() / 1e-3 > 1.0)) {
    throw Error("coaxial offset: " + cam.name + " does not see that direction across the rod (it looks along it)");
  }
  tracking::RodAxisSearch rod;
  rod.from = rod_a;
  rod.to = rod_b;
  rod.search_px = s.search_px;
  rod.expected_width_px = expected_width(s.hole_centre, s.rod_radius_mm);
  rod.min_step = s.min_step;
  out.rod = tracking::find_bright_rod_axis(grey, rod);
  if (!out.rod.ok()) {
    out.failure = "the rod's axis in " + cam.name + ": " + out.rod.failure;
    return out;
  }
  tracking::RodAxisSearch peg;
  peg.from = peg_a;
  peg.to = peg_b;
  peg.search_px = s.search_px;
  peg.expected_width_px = expected_width(s.peg_tip, s.peg_radius_mm);
  peg.min_step = s.min_step;
  out.peg = tracking::find_bright_rod_axis(grey, peg);
  if (!out.peg.ok()) {
    out.failure = "the peg's axis in " + cam.name + ": " + out.peg.failure;
    return out;
  }

  // Where the face cuts the rod's axis in the image, and the image direction of `across` there.
  const Eigen::Vector2d q = out.rod.axis.project(face);
  const Eigen::Vector2d moved = cam.project(s.hole_centre + 1e-3 * s.across) - face;
  Eigen::Vector2d n = out.rod.axis.normal();
  if (n.dot(moved) < 0) n = -n;
  out.px_per_mm = n.dot(moved) / 1e-3;
  if (!(out.px_per_mm > 1.0)) throw Error("coaxial offset: " + cam.name + " does not see that direction across the rod");
  const double cos_pr = out.peg.axis.normal().dot(n);
  if (!(std::abs(cos_pr) > 0.9)) {
    out.failure = "the peg's axis in " + cam.name + " is not along the rod's (" +
                  std::to_string(std::acos(std::min(1.0, std::abs(cos_pr))) * 180 / M_PI) + " deg apart)";
    return out;
  }
  out.offset_px = -out.peg.axis.signed_distance(q) / cos_pr;
  if (s.side != 0) {
    // Each cylinder's lit silhouette, less its radius, in place of its axis.
    const double side = s.side > 0 ? 1.0 : -1.0;
    const double rod_r_px = 0.5 * out.rod.width_px, peg_r_px = 0.5 * out.peg.width_px;
    const double rod_edge = silhouette_offset_px(grey, out.rod.axis, rod_a, rod_b, n, side, rod_r_px, 0.25 * rod_r_px + 3,
                                                 s.min_step, q, out.rod_edge_points);
    const Eigen::Vector2d q_peg = out.peg.axis.project(q);
    const double peg_edge = silhouette_offset_px(grey, out.peg.axis, peg_a, peg_b, n, side, peg_r_px, 2.0, s.min_step, q_peg,
                                                 out.peg_edge_points);
    if (!std::isfinite(rod_edge) || !std::isfinite(peg_edge)) {
      out.failure = std::string("the ") + (std::isfinite(rod_edge) ? "peg's" : "rod's") + " silhouette on the " +
                    (side > 0 ? "+" : "-") + " side in " + cam.name + " was not found";
      return out;
    }
    const double rod_radius_px = s.rod_radius_mm * out.px_per_mm, peg_radius_px = s.peg_radius_mm * out.px_per_mm;
    out.offset_px += (peg_edge - side * peg_radius_px) - (rod_edge - side * rod_radius_px);
  }
  out.offset_mm = out.offset_px / out.px_per_mm;
  const double rod_sigma = line_sigma_px(out.rod, (rod_b - rod_a).norm(), (q - 0.5 * (rod_a + rod_b)).norm());
  const double peg_sigma = line_sigma_px(out.peg, (peg_b - peg_a).norm(), (q - 0.5 * (peg_a + peg_b)).norm());
  // At least 0.1 px per line: the sub-pixel edges move by up to that with where an edge falls in
  // its pixel (measured on rendered bars, coaxial_offset_test), which no scatter shows.
  constexpr double kFloorPx = 0.1;
  out.sigma_mm = std::hypot(std::max(rod_sigma, kFloorPx), std::max(peg_sigma, kFloorPx)) / out.px_per_mm;
  return out;
}

}  // namespace loupe::assembly
