#include "assembly/coaxial_offset.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.h"
#include "tracking/bright_rod_end.h"
#include "tracking/shaded_bar_fit.h"
#include "tracking/shaded_edge_fit.h"

namespace loupe::assembly {
namespace {

// The least one sigma per cylinder (px): see CoaxialOffset::sigma_mm.
constexpr double kFloorPx = 0.1;

double median_of(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The points whose offsets lie within 1 px of the offsets' median (empty when fewer than 8,
// before or after).
std::vector<Eigen::Vector2d> near_median(const std::vector<Eigen::Vector2d>& points, const std::vector<double>& offsets) {
  if (offsets.size() < 8) return {};
  const double m = median_of(offsets);
  std::vector<Eigen::Vector2d> kept;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (std::abs(offsets[i] - m) <= 1.0) kept.push_back(points[i]);
  }
  if (kept.size() < 8) return {};
  return kept;
}

// One sigma of a fitted line's offset at a point `from_centre_px` along it from the middle of the
// stretch it was fitted on (stations spread evenly over `length_px`): the scatter of the
// stations, over their number, grown by the lever of extrapolating.
double line_sigma_px(const tracking::RodAxis& a, double length_px, double from_centre_px) {
  const double n = std::max(1, a.used);
  const double spread = std::max(length_px * length_px / 12.0, 1.0);
  return a.rms_px * std::sqrt(1.0 / n + from_centre_px * from_centre_px / (n * spread));
}

// The image about a stretch of an axis, smoothed by 1 px in floating point, sampled bilinearly
// (NaN outside it).
class SmoothedPatch {
 public:
  SmoothedPatch(const cv::Mat& grey, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double reach) {
    box_ = cv::Rect(cv::Point(static_cast<int>(std::floor(std::min(a.x(), b.x()) - reach)),
                              static_cast<int>(std::floor(std::min(a.y(), b.y()) - reach))),
                    cv::Point(static_cast<int>(std::ceil(std::max(a.x(), b.x()) + reach)),
                              static_cast<int>(std::ceil(std::max(a.y(), b.y()) + reach)))) &
           cv::Rect(0, 0, grey.cols, grey.rows);
    if (box_.area() == 0) return;
    grey(box_).convertTo(roi_, CV_32F);
    cv::GaussianBlur(roi_, roi_, cv::Size(0, 0), 1.0);
  }
  bool empty() const { return roi_.empty(); }
  double operator()(const Eigen::Vector2d& p) const {
    const double x = p.x() - box_.x, y = p.y() - box_.y;
    const int u = static_cast<int>(std::floor(x)), v = static_cast<int>(std::floor(y));
    if (u < 0 || v < 0 || u + 1 >= roi_.cols || v + 1 >= roi_.rows) return std::nan("");
    const double fu = x - u, fv = y - v;
    auto px = [&](int i, int j) { return static_cast<double>(roi_.at<float>(j, i)); };
    return (1 - fv) * ((1 - fu) * px(u, v) + fu * px(u + 1, v)) + fv * ((1 - fu) * px(u, v + 1) + fu * px(u + 1, v + 1));
  }

 private:
  cv::Rect box_;
  cv::Mat roi_;
};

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
  const SmoothedPatch g(grey, a, b, radius_px + window_px + 6);
  if (g.empty()) return {};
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
  return near_median(points, offsets);
}

// A thin cylinder's middle at stations every 2 px along its measured axis between the points
// nearest `from` and `to`: each profile across it along n (on the image smoothed by 1 px, 3 sigma
// and 1 px beyond its silhouettes wherever in the search its middle lies) fitted as a bar of
// width_px blurred by sigma, its brightness quadratic across it (tracking::fit_shaded_bar).
// Returns the middles within 1 px of their median offset from the axis (empty when fewer than 8).
std::vector<Eigen::Vector2d> bar_middles(const cv::Mat& grey, const Line2d& axis, const Eigen::Vector2d& from,
                                         const Eigen::Vector2d& to, const Eigen::Vector2d& n, double width_px,
                                         double sigma) {
  const Eigen::Vector2d a = axis.project(from), b = axis.project(to);
  const double length = (b - a).norm();
  if (!(length > 4)) return {};
  const Eigen::Vector2d along = (b - a) / length;
  // The axis is the midline of its silhouettes' steepest changes, which on a peg lit from one
  // side lies up to 3 px towards the light: the middle is searched over most of its width.
  const double reach = std::max(2.0, 0.6 * width_px);
  const double half = 0.5 * width_px + 3 * sigma + 1 + reach;
  const SmoothedPatch g(grey, a, b, half + 4);
  if (g.empty()) return {};
  std::vector<Eigen::Vector2d> middles;
  std::vector<double> offsets;
  for (double sk = 1.0; sk < length - 1.0; sk += 2.0) {
    const Eigen::Vector2d c = a + sk * along;
    std::vector<double> ts, gs;
    for (double t = -half; t <= half + 1e-9; t += 0.25) {
      ts.push_back(t);
      gs.push_back(g(c + t * n));
    }
    const tracking::ShadedBarFit f = tracking::fit_shaded_bar(ts, gs, 0.0, reach, width_px, sigma, true);
    if (!f.ok || !(f.brightness > 0)) continue;
    middles.push_back(c + f.middle * n);
    offsets.push_back(f.middle);
  }
  return near_median(middles, offsets);
}

// How far p lies from `line` along n (px), whichever way the line's normal points.
double along_from(const Line2d& line, const Eigen::Vector2d& n, const Eigen::Vector2d& p) {
  return line.signed_distance(p) / line.normal().dot(n);
}

// One sigma of a line fitted to `pts` at `at`: the points' scatter about it, over their number,
// grown by the lever from their centre.
double fitted_line_sigma_px(const Line2d& line, const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector2d& at) {
  Eigen::Vector2d centre(0, 0);
  double ss = 0;
  for (const auto& p : pts) centre += p, ss += std::pow(line.signed_distance(p), 2);
  const double n = static_cast<double>(pts.size());
  centre /= n;
  const double length = (pts.front() - pts.back()).norm();
  const double lever = (at - centre).dot(line.direction());
  return std::sqrt(ss / n) * std::sqrt(1.0 / n + lever * lever / (n * std::max(length * length / 12.0, 1.0)));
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
  auto find_axis = [&](const Eigen::Vector2d& from, const Eigen::Vector2d& to, const Eigen::Vector3d& at, double radius_mm,
                       double search_px) {
    tracking::RodAxisSearch search;
    search.from = from;
    search.to = to;
    search.search_px = search_px;
    search.expected_width_px = expected_width(at, radius_mm);
    search.min_step = s.min_step;
    return tracking::find_bright_rod_axis(grey, search);
  };
  // The rod first, over a wide search and a long stretch (the camera's pointing error moves it
  // across and along: 45-90 px at three times the declared mounting tolerance), then again over
  // its stretch behind the face: where the face is found (side != 0), else as predicted.
  const tracking::RodAxis rough = find_axis(rod_a, cam.project(s.hole_centre + s.rod_search_to_mm * s.hole_axis), s.hole_centre,
                                            s.rod_radius_mm, s.rod_search_px);
  if (!rough.ok()) {
    out.failure = "the rod's axis in " + cam.name + ": " + rough.failure;
    return out;
  }
  // How far the image lies from the prediction, as the rod's face shows it (side != 0): the peg is
  // searched about its prediction moved by it.
  Eigen::Vector2d shift(0, 0);
  tracking::RodEnd rod_end;
  if (s.side != 0) {
    tracking::RodEndSearch end_search;
    end_search.search_px = s.face_search_px;
    end_search.min_step = s.min_step;
    end_search.around = face;
    rod_end = tracking::find_bright_rod_end(grey, rough.axis.flipped(), end_search);
    if (!rod_end.ok()) {
      out.failure = "the rod's face in " + cam.name + ": " + rod_end.failure;
      return out;
    }
    shift = rod_end.end_px - face;
  }
  out.rod = s.side != 0 ? find_axis(rod_a + shift, rod_b + shift, s.hole_centre, s.rod_radius_mm, s.search_px)
                        : find_axis(rough.axis.project(rod_a), rough.axis.project(rod_b), s.hole_centre, s.rod_radius_mm, s.search_px);
  if (!out.rod.ok()) {
    out.failure = "the rod's axis in " + cam.name + ": " + out.rod.failure;
    return out;
  }
  out.peg = find_axis(peg_a + shift, peg_b + shift, s.peg_tip, s.peg_radius_mm, s.search_px);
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
    // The profiles in place of the axes, over stretches taken from where the rod's face and the
    // peg's end are found (the prediction's error would move them onto what the rod rests on, or
    // off the peg's end).
    const double side = s.side > 0 ? 1.0 : -1.0;
    tracking::RodEndSearch end_search;
    end_search.min_step = s.min_step;
    // The peg's end is searched where the gap to the face as found puts it: the camera's pointing
    // error (24-45 px as declared) moves the prediction of both, and a search about the tip's own
    // prediction took the jaws' front, 65 px behind the tip, for the peg's end (the peg's stretch
    // then lay between the jaws, 19 um off).
    end_search.search_px = s.peg_end_search_px;
    end_search.around = cam.project(s.peg_tip) + shift;
    const tracking::RodEnd peg_end = tracking::find_bright_rod_end(grey, out.peg.axis, end_search);
    if (!peg_end.ok()) {
      out.failure = "the peg's end in " + cam.name + ": " + peg_end.failure;
      return out;
    }
    out.rod_face_px = rod_end.end_px;
    out.peg_end_px = peg_end.end_px;
    const double k = out.px_per_mm;
    const Eigen::Vector2d rod_in = out.rod.axis.direction(), peg_back = -out.peg.axis.direction();
    const double rod_r_px = 0.5 * out.rod.width_px;
    const Eigen::Vector2d rod_from = rod_end.end_px + s.rod_from_mm * k * rod_in, rod_to = rod_end.end_px + s.rod_to_mm * k * rod_in;
    // The rod's middle from both its silhouettes, each fitted as a blurred step with a ramp
    // inside: the lit one over the long stretch (its line, and the blur: it is evenly shaded), the
    // shaded one behind the face only, fitted with that blur, for the diameter.
    double sigma = 0.0;
    const std::vector<Eigen::Vector2d> lit_pts =
        silhouette_points(grey, out.rod.axis, rod_from, rod_end.end_px + s.rod_lit_to_mm * k * rod_in, n, side, rod_r_px,
                          0.25 * rod_r_px + 3, 4.0, s.min_step, sigma);
    out.edge_sigma_px = sigma;
    const std::vector<Eigen::Vector2d> shaded_pts =
        lit_pts.empty() ? std::vector<Eigen::Vector2d>{}
                        : silhouette_points(grey, out.rod.axis, rod_from, rod_to, n, -side, rod_r_px, 0.25 * rod_r_px + 3, 4.0,
                                            s.min_step, sigma);
    if (lit_pts.empty() || shaded_pts.empty()) {
      out.failure = std::string("the rod's silhouette on the ") + ((lit_pts.empty() ? side : -side) > 0 ? "+" : "-") +
                    " side in " + cam.name + " was not found";
      return out;
    }
    const Line2d lit = Line2d::fit_total_least_squares(lit_pts);
    if (!(std::abs(lit.normal().dot(n)) > 0.9)) {
      out.failure = "the rod's lit silhouette in " + cam.name + " is not along its axis";
      return out;
    }
    // Its diameter as imaged (the shaded points' mean distance from the lit line) gives the scale
    // at the rod's depth (the peg's too): the nominal camera's, off by its focal length's and
    // distance's errors (0.3 % is 3 um on the rod's radius), is only checked against it.
    double across_sum = 0, across_sum2 = 0;
    for (const auto& p : shaded_pts) {
      const double d = along_from(lit, n, p);
      across_sum += d, across_sum2 += d * d;
    }
    const double ns = static_cast<double>(shaded_pts.size());
    out.rod_diameter_px = std::abs(across_sum / ns);
    const double diameter_sigma_px = std::sqrt(std::max(0.0, across_sum2 / ns - std::pow(across_sum / ns, 2)) / ns);
    const double scale = out.rod_diameter_px / (2 * s.rod_radius_mm);
    if (std::abs(scale / k - 1) > 0.05) {
      out.failure = "the rod's silhouettes in " + cam.name + " lie " + std::to_string(out.rod_diameter_px) +
                    " px apart, where its diameter and the camera give " + std::to_string(2 * s.rod_radius_mm * k) + " px";
      return out;
    }
    out.px_per_mm = scale;
    // The peg's middle from its whole profile: a shaded bar of its diameter at that scale.
    const std::vector<Eigen::Vector2d> peg_pts =
        bar_middles(grey, out.peg.axis, peg_end.end_px + s.peg_to_mm * scale * peg_back,
                    peg_end.end_px + s.peg_from_mm * scale * peg_back, n, 2 * s.peg_radius_mm * scale, sigma);
    out.rod_edge_points = static_cast<int>(std::min(lit_pts.size(), shaded_pts.size()));
    out.peg_edge_points = static_cast<int>(peg_pts.size());
    if (peg_pts.empty()) {
      out.failure = "the peg's profile in " + cam.name + " was not found";
      return out;
    }
    // The peg's middles against the rod's middle line, extended to them.
    std::vector<double> heights;
    for (const auto& p : peg_pts) heights.push_back(along_from(lit, n, p) + side * 0.5 * out.rod_diameter_px);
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
    out.offset_px = mean;
    out.offset_mm = mean / scale;
    peg_centre /= used;
    const double rod_sigma = std::hypot(fitted_line_sigma_px(lit, lit_pts, peg_centre), 0.5 * diameter_sigma_px);
    const double peg_sigma = std::sqrt(std::max(0.0, sum2 / used - mean * mean) / used);
    out.sigma_mm = std::hypot(std::max(rod_sigma, kFloorPx), std::max(peg_sigma, kFloorPx)) / scale;
    return out;
  }
  out.offset_mm = out.offset_px / out.px_per_mm;
  const double rod_sigma = line_sigma_px(out.rod, (rod_b - rod_a).norm(), (q - 0.5 * (rod_a + rod_b)).norm());
  const double peg_sigma = line_sigma_px(out.peg, (peg_b - peg_a).norm(), (q - 0.5 * (peg_a + peg_b)).norm());
  out.sigma_mm = std::hypot(std::max(rod_sigma, kFloorPx), std::max(peg_sigma, kFloorPx)) / out.px_per_mm;
  return out;
}

}  // namespace loupe::assembly
