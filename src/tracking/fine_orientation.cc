#include "tracking/fine_orientation.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::tracking {
namespace {

void check_pairs(const std::vector<LeverCorners>& corners, const std::vector<Line2d>& groove_lines) {
  if (corners.empty()) throw Error("fine orientation: no lever corners");
  if (corners.size() != groove_lines.size()) {
    throw Error("fine orientation: " + std::to_string(corners.size()) + " levers but " +
                std::to_string(groove_lines.size()) + " groove lines");
  }
  for (std::size_t r = 0; r < corners.size(); ++r) {
    if (!corners[r].p.allFinite() || !corners[r].q.allFinite()) {
      throw Error("fine orientation: corners of lever " + std::to_string(r + 1) + " are not finite");
    }
  }
}

// The six (normal, distance) terms of eq (10): distance(t) = d0 - n . t.
struct Term {
  Eigen::Vector2d n;
  double d0;
};

std::vector<Term> terms_of(const std::vector<LeverCorners>& corners, const std::vector<Line2d>& lines) {
  std::vector<Term> terms;
  for (std::size_t r = 0; r < corners.size(); ++r) {
    const Line2d l = Line2d::from_coefficients(lines[r].a, lines[r].b, lines[r].c);
    terms.push_back({l.normal(), l.signed_distance(corners[r].p)});
    terms.push_back({l.normal(), l.signed_distance(corners[r].q)});
  }
  return terms;
}

}  // namespace

std::vector<LeverCorners> lever_corners(const std::vector<LeverLines>& levers) {
  std::vector<LeverCorners> out;
  for (std::size_t r = 0; r < levers.size(); ++r) {
    const auto p = intersection(levers[r].p, levers[r].b, 1e-6);
    const auto q = intersection(levers[r].q, levers[r].b, 1e-6);
    if (!p || !q) {
      throw Error("lever corners: lever " + std::to_string(r + 1) + ": L_" + (p ? "q" : "p") +
                  " is parallel to L_b");
    }
    out.push_back({*p, *q});
  }
  return out;
}

std::vector<LeverCorners> corners_at_width(const std::vector<LeverCorners>& corners, double width_px) {
  if (!(width_px > 0.0)) throw Error("lever corners: the lever's width must be > 0 px");
  std::vector<LeverCorners> out;
  for (std::size_t r = 0; r < corners.size(); ++r) {
    const Eigen::Vector2d d = corners[r].p - corners[r].q;
    if (!(d.norm() > 1e-9)) throw Error("lever corners: lever " + std::to_string(r + 1) + "'s P and Q coincide");
    const Eigen::Vector2d middle = 0.5 * (corners[r].p + corners[r].q), half = 0.5 * width_px * d.normalized();
    out.push_back({middle + half, middle - half});
  }
  return out;
}

double corner_distance_sum(const std::vector<LeverCorners>& corners, const std::vector<Line2d>& groove_lines,
                           const Eigen::Vector2d& translation) {
  check_pairs(corners, groove_lines);
  double s = 0.0;
  for (const Term& t : terms_of(corners, groove_lines)) s += std::abs(t.d0 - t.n.dot(translation));
  return s;
}

Eigen::Vector2d corner_translation(const std::vector<LeverCorners>& corners,
                                   const std::vector<Line2d>& groove_lines, FineObjective objective) {
  check_pairs(corners, groove_lines);
  const std::vector<Term> terms = terms_of(corners, groove_lines);
  if (objective == FineObjective::kLeastSquares) {
    Eigen::Matrix2d ntn = Eigen::Matrix2d::Zero();
    Eigen::Vector2d ntd = Eigen::Vector2d::Zero();
    for (const Term& t : terms) {
      ntn += t.n * t.n.transpose();
      ntd += t.n * t.d0;
    }
    // The smaller eigenvalue of sum n n^T is ~0 when every groove line is parallel.
    if (ntn.determinant() <= 1e-6 * ntn.trace() * ntn.trace()) {
      throw Error("fine orientation: the groove lines are parallel; they do not fix (u_t, v_t)");
    }
    return ntn.inverse() * ntd;
  }
  // L1: S(t) is convex and piecewise linear; a minimum lies at a vertex where two terms vanish.
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector2d best_t = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < terms.size(); ++i) {
    for (std::size_t j = i + 1; j < terms.size(); ++j) {
      Eigen::Matrix2d m;
      m.row(0) = terms[i].n.transpose();
      m.row(1) = terms[j].n.transpose();
      if (std::abs(m.determinant()) < 1e-6) continue;  // parallel lines: no vertex
      const Eigen::Vector2d t = m.inverse() * Eigen::Vector2d(terms[i].d0, terms[j].d0);
      double s = 0.0;
      for (const Term& k : terms) s += std::abs(k.d0 - k.n.dot(t));
      if (s < best) best = s, best_t = t;
    }
  }
  if (!std::isfinite(best)) {
    throw Error("fine orientation: the groove lines are parallel; they do not fix (u_t, v_t)");
  }
  return best_t;
}

cv::Mat otsu_region(const cv::Mat& image, const cv::Rect& roi, const OtsuRegionOptions& options) {
  if (image.empty()) throw Error("otsu region: empty image");
  cv::Mat grey;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.type() == CV_8UC1) {
    grey = image;
  } else {
    throw Error("otsu region: expected an 8-bit grey or BGR image");
  }
  const cv::Rect full(0, 0, grey.cols, grey.rows);
  const cv::Rect r = roi.empty() ? full : roi;
  if ((r & full) != r) throw Error("otsu region: the roi lies outside the image");
  cv::Mat part = grey(r).clone();  // never blur the caller's image
  if (options.blur_kernel_px > 1) {
    if (options.blur_kernel_px % 2 == 0) throw Error("otsu region: blur_kernel_px must be odd");
    cv::GaussianBlur(part, part, cv::Size(options.blur_kernel_px, options.blur_kernel_px), 0);
  }
  cv::Mat mask = cv::Mat::zeros(grey.size(), CV_8UC1);
  cv::Mat out = mask(r);
  cv::threshold(part, out, 0, 255,
                (options.part_is_bright ? cv::THRESH_BINARY : cv::THRESH_BINARY_INV) | cv::THRESH_OTSU);
  return mask;
}

void FineOrientationOptions::check() const {
  if (!(epsilon_rad >= 0.0)) throw Error("fine orientation: epsilon must be >= 0");
  if (!(inset_px >= 0.0)) throw Error("fine orientation: inset_px must be >= 0");
}

FineOrientation fine_orientation(const std::vector<LeverCorners>& corners, const std::vector<Line2d>& groove_lines,
                                 const cv::Mat& region, const FineOrientationOptions& options) {
  options.check();
  check_pairs(corners, groove_lines);
  if (region.empty() || region.type() != CV_8UC1) {
    throw Error("fine orientation: the region R must be a non-empty 8-bit mask");
  }
  FineOrientation out;
  out.translation = corner_translation(corners, groove_lines, options.objective);
  out.distance_sum_px = corner_distance_sum(corners, groove_lines, out.translation);
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const LeverCorners& c : corners) centroid += c.p + c.q - 2.0 * out.translation;
  centroid /= 2.0 * static_cast<double>(corners.size());
  auto inside = [&](const Eigen::Vector2d& x) {
    const int u = static_cast<int>(std::lround(x.x()));
    const int v = static_cast<int>(std::lround(x.y()));
    if (u < 0 || v < 0 || u >= region.cols || v >= region.rows) return false;
    return region.at<std::uint8_t>(v, u) != 0;
  };
  bool any_p = false, any_q = false;
  for (std::size_t r = 0; r < corners.size(); ++r) {
    const Line2d l = Line2d::from_coefficients(groove_lines[r].a, groove_lines[r].b, groove_lines[r].c);
    const Eigen::Vector2d inward = l.normal() * (l.signed_distance(centroid) >= 0.0 ? 1.0 : -1.0);
    LeverCorners t{corners[r].p - out.translation + options.inset_px * inward,
                   corners[r].q - out.translation + options.inset_px * inward};
    const bool p_in = inside(t.p), q_in = inside(t.q);
    out.p_in_region.push_back(p_in);
    out.q_in_region.push_back(q_in);
    out.translated.push_back(t);
    any_p = any_p || p_in;
    any_q = any_q || q_in;
  }
  if (any_p && !any_q) out.delta_theta_c1_rad = options.epsilon_rad;
  if (any_q && !any_p) out.delta_theta_c1_rad = -options.epsilon_rad;
  out.both_in_region = any_p && any_q;
  return out;
}

}  // namespace loupe::tracking
