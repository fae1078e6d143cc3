#include "assembly/coaxial_offset.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"
#include "tracking/bright_rod_end.h"
#include "tracking/shaded_edge_fit.h"

namespace loupe::assembly {
namespace {

// The least one sigma per cylinder (px): see CoaxialOffset::sigma_mm.
constexpr double kFloorPx = 0.1;

double median_of(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// One sigma of a fitted line's offset at a point `from_centre_px` along it from the middle of the
// stretch it was fitted on (stations spread evenly over `length_px`): the scatter of the
// stations, over their number, grown by the lever of extrapolating.
double line_sigma_px(const tracking::RodAxis& a, double length_px, double from_centre_px) {
  const double n = std::max(1, a.used);
  const double spread = std::max(length_px * length_px / 12.0, 1.0);
  return a.rms_px * std::sqrt(1.0 / n + from_centre_px * from_centre_px / (n * spread));
}

// A cylinder's silhouette on one side of its measured axis, between the axis's points nearest
// `from` and `to`: at stations every 2 px, the steepest fall of brightness outwards within
// +-window_px of axis + side * radius_px (on the image smoothed by 1 px), then the edge fitted as a
// blurred step with a ramp inside (tracking::fit_shaded_edge, inside_px of the profile within the
// part and 3 px outside) with the blur `sigma`, or where that is <= 0 one fitted at every third
// station and their median (returned in sigma). Returns the edge points within 1 px of the
// stations' median offset from the axis (empty when fewer than 8).
std::vector<Eigen::Vector2d> silhouette_points(const cv::Mat& grey, const Line2d& axis, const Eigen::Vector2d& from,
                                               const Eigen::Vector2d& to, const Eigen::Vector2d& n, double side,
                                               double radius_px, double window_px, double inside_px, double min_step,
                                               double& sigma) {
  const Eigen::Vector2d a = axis.project(from), b = axis.project(to);
  const double length = (b - a).norm();
  if (!(length > 4)) return {};
  const Eigen::Vector2d along = (b - a) / length, out = side * n;
  const double reach = radius_px + window_px + 6;
  const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::floor(std::min(a.x(), b.x()) - reach)),
                                          static_cast<int>(std::floor(std::min(a.y(), b.y()) - reach))),
                                cv::Point(static_cast<int>(std::ceil(std::max(a.x(), b.x()) + reach)),
                                          static_cast<int>(std::ceil(std::max(a.y(), b.y()) + reach)))) &
                       cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.area() == 0) return {};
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
  // Each station's steepest fall outwards (its centre and offset), the start of its fit.
  std::vector<Eigen::Vector2d> centres;
  std::vector<double> steepest;
  for (double sk = 1.0; sk < length - 1.0; sk += 2.0) {
    const Eigen::Vector2d c = a + sk * along;
    double best = -std::numeric_limits<double>::infinity(), best_t = 0;
    for (double t = radius_px - window_px; t <= radius_px + window_px + 1e-9; t += kStep) {
      const double fall = g(c + (t - 1.0) * out) - g(c + (t + 1.0) * out);
      if (std::isfinite(fall) && fall > best) best = fall, best_t = t;
    }
    if (!(best >= min_step)) continue;
    centres.push_back(c);
    steepest.push_back(best_t);
  }
  auto fit = [&](std::size_t i, double s) {
    std::vector<double> ts, gs;
    for (double t = steepest[i] - inside_px; t <= steepest[i] + 3.0 + 1e-9; t += kStep) {
      ts.push_back(t);
      gs.push_back(g(centres[i] + t * out));
    }
    return tracking::fit_shaded_edge(ts, gs, steepest[i], 1.0, s);
  };
  if (centres.size() < 8) return {};
  if (!(sigma > 0)) {
    std::vector<double> sigmas;
    for (std::size_t i = 0; i < centres.size(); i += 3) {
      const tracking::ShadedEdgeFit f = fit(i, 0.0);
      if (f.ok && f.step > 0) sigmas.push_back(f.sigma);
    }
    if (sigmas.size() < 3) return {};
    sigma = median_of(sigmas);
  }
  std::vector<Eigen::Vector2d> points;
  std::vector<double> offsets;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const tracking::ShadedEdgeFit f = fit(i, sigma);
    if (!f.ok || !(f.step > 0)) continue;
    points.push_back(centres[i] + f.edge * out);
    offsets.push_back(f.edge);
  }
  if (offsets.size() < 8) return {};
  const double m = median_of(offsets);
  std::vector<Eigen::Vector2d> kept;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (std::abs(offsets[i] - m) <= 1.0) kept.push_back(points[i]);
  }
  if (kept.size() < 8) return {};
  return kept;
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
  auto find_axis = [&](const Eigen::Vector2d& from, const Eigen::Vector2d& to, const Eigen::Vector3d& at, double radius_mm) {
    tracking::RodAxisSearch search;
    search.from = from;
    search.to = to;
    search.search_px = s.search_px;
    search.expected_width_px = expected_width(at, radius_mm);
    search.min_step = s.min_step;
    return tracking::find_bright_rod_axis(grey, search);
  };
  out.rod = find_axis(rod_a, rod_b, s.hole_centre, s.rod_radius_mm);
  if (!out.rod.ok()) {
    out.failure = "the rod's axis in " + cam.name + ": " + out.rod.failure;
    return out;
  }
  out.peg = find_axis(peg_a, peg_b, s.peg_tip, s.peg_radius_mm);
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
    // Each cylinder's lit silhouette, less its radius, in place of its axis. The stretches are
    // taken from where the rod's face and the peg's end are found along their axes (the
    // prediction's error would move them onto what the rod rests on, or off the peg's end).
    const double side = s.side > 0 ? 1.0 : -1.0;
    tracking::RodEndSearch end_search;
    end_search.search_px = s.face_search_px;
    end_search.min_step = s.min_step;
    end_search.around = face;
    const tracking::RodEnd rod_end = tracking::find_bright_rod_end(grey, out.rod.axis.flipped(), end_search);
    end_search.search_px = s.peg_end_search_px;
    end_search.around = cam.project(s.peg_tip);
    const tracking::RodEnd peg_end = tracking::find_bright_rod_end(grey, out.peg.axis, end_search);
    if (!rod_end.ok() || !peg_end.ok()) {
      out.failure = std::string("the ") + (rod_end.ok() ? "peg's end" : "rod's face") + " in " + cam.name + ": " +
                    (rod_end.ok() ? peg_end.failure : rod_end.failure);
      return out;
    }
    out.rod_face_px = rod_end.end_px;
    out.peg_end_px = peg_end.end_px;
    const double k = out.px_per_mm;
    const Eigen::Vector2d rod_in = out.rod.axis.direction(), peg_back = -out.peg.axis.direction();
    const double rod_r_px = 0.5 * out.rod.width_px, peg_r_px = 0.5 * out.peg.width_px;
    // The blur from the rod's long, evenly shaded silhouette; the peg's (at the same depth) fitted with it.
    double sigma = 0.0;
    const std::vector<Eigen::Vector2d> rod_pts =
        silhouette_points(grey, out.rod.axis, rod_end.end_px + s.rod_from_mm * k * rod_in, rod_end.end_px + s.rod_to_mm * k * rod_in,
                          n, side, rod_r_px, 0.25 * rod_r_px + 3, 4.0, s.min_step, sigma);
    out.edge_sigma_px = sigma;
    const std::vector<Eigen::Vector2d> peg_pts =
        rod_pts.empty() ? std::vector<Eigen::Vector2d>{}
                        : silhouette_points(grey, out.peg.axis, peg_end.end_px + s.peg_to_mm * k * peg_back,
                                            peg_end.end_px + s.peg_from_mm * k * peg_back, n, side, peg_r_px, 2.0,
                                            std::min(2.5, 2 * peg_r_px - 3 * sigma), s.min_step, sigma);
    out.rod_edge_points = static_cast<int>(rod_pts.size());
    out.peg_edge_points = static_cast<int>(peg_pts.size());
    if (rod_pts.empty() || peg_pts.empty()) {
      out.failure = std::string("the ") + (rod_pts.empty() ? "rod's" : "peg's") + " silhouette on the " + (side > 0 ? "+" : "-") +
                    " side in " + cam.name + " was not found";
      return out;
    }
    // The peg's silhouette against the rod's, extended: their heights differ by the offset plus
    // the radii's difference.
    const Line2d rod_edge = Line2d::fit_total_least_squares(rod_pts);
    const double cos_en = rod_edge.normal().dot(n);
    if (!(std::abs(cos_en) > 0.9)) {
      out.failure = "the rod's silhouette in " + cam.name + " is not along its axis";
      return out;
    }
    std::vector<double> heights;
    for (const auto& p : peg_pts) heights.push_back(rod_edge.signed_distance(p) / cos_en);
    const double m = median_of(heights);
    double sum = 0, sum2 = 0;
    int used = 0;
    Eigen::Vector2d peg_centre(0, 0);
    for (std::size_t i = 0; i < heights.size(); ++i) {
      if (std::abs(heights[i] - m) > 1.0) continue;
      sum += heights[i], sum2 += heights[i] * heights[i], ++used;
      peg_centre += peg_pts[i];
    }
    const double mean = sum / used;
    out.offset_px = mean - side * (s.peg_radius_mm - s.rod_radius_mm) * k;
    out.offset_mm = out.offset_px / k;
    // The rod's line at the peg: its points' scatter grown by the lever from their centre; the
    // peg's heights' mean.
    Eigen::Vector2d rod_centre(0, 0);
    double rod_ss = 0;
    for (const auto& p : rod_pts) rod_centre += p, rod_ss += std::pow(rod_edge.signed_distance(p), 2);
    rod_centre /= static_cast<double>(rod_pts.size());
    const double nr = static_cast<double>(rod_pts.size());
    const double rod_length = (rod_pts.front() - rod_pts.back()).norm();
    const double lever = (peg_centre / used - rod_centre).dot(rod_edge.direction());
    const double rod_sigma = std::sqrt(rod_ss / nr) * std::sqrt(1.0 / nr + lever * lever / (nr * std::max(rod_length * rod_length / 12.0, 1.0)));
    const double peg_sigma = std::sqrt(std::max(0.0, sum2 / used - mean * mean) / used);
    out.sigma_mm = std::hypot(std::max(rod_sigma, kFloorPx), std::max(peg_sigma, kFloorPx)) / k;
    return out;
  }
  out.offset_mm = out.offset_px / out.px_per_mm;
  const double rod_sigma = line_sigma_px(out.rod, (rod_b - rod_a).norm(), (q - 0.5 * (rod_a + rod_b)).norm());
  const double peg_sigma = line_sigma_px(out.peg, (peg_b - peg_a).norm(), (q - 0.5 * (peg_a + peg_b)).norm());
  out.sigma_mm = std::hypot(std::max(rod_sigma, kFloorPx), std::max(peg_sigma, kFloorPx)) / out.px_per_mm;
  return out;
}

}  // namespace loupe::assembly
