#include "tracking/line_extractor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.h"

namespace loupe::tracking {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

std::string rect_text(const cv::Rect& r) {
  return "(" + std::to_string(r.x) + ", " + std::to_string(r.y) + ", " + std::to_string(r.width) +
         ", " + std::to_string(r.height) + ")";
}

std::string fixed(double v, int digits = 2) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

struct HoughSegment {
  Eigen::Vector2d p1, p2;  // ROI pixels
  int votes = 0;
};

// Progressive probabilistic Hough transform over the edge pixels of `edges` (CV_8U, non-zero =
// edge) with normal angles `thetas`: points are voted in random order; when a point's best bin
// reaches min_votes, the line through it at that angle is walked both ways over the edge mask
// (bridging gaps of up to max_gap_px, looking one pixel either side of the walk); a walk of at
// least min_length_px is a segment, and its points leave the mask and the accumulator.
std::vector<HoughSegment> probabilistic_hough(const cv::Mat& edges, const std::vector<double>& thetas,
                                              const LineExtractorOptions& o) {
  const int w = edges.cols, h = edges.rows;
  const int nt = static_cast<int>(thetas.size());
  const double inv_rho = 1.0 / o.hough_rho_step_px;
  const int r_off = static_cast<int>(std::ceil(std::hypot(w, h) * inv_rho)) + 1;
  const int nr = 2 * r_off + 1;
  std::vector<float> cs(static_cast<std::size_t>(nt)), sn(cs.size());
  for (int t = 0; t < nt; ++t) {
    cs[static_cast<std::size_t>(t)] = static_cast<float>(std::cos(thetas[static_cast<std::size_t>(t)]) * inv_rho);
    sn[static_cast<std::size_t>(t)] = static_cast<float>(std::sin(thetas[static_cast<std::size_t>(t)]) * inv_rho);
  }
  std::vector<std::int32_t> acc(static_cast<std::size_t>(nt) * static_cast<std::size_t>(nr), 0);

  // mask: 0 none or consumed, 1 edge not yet voted, 2 edge voted.
  cv::Mat mask(h, w, CV_8U);
  std::vector<cv::Point> points;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* e = edges.ptr<std::uint8_t>(y);
    std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      m[x] = e[x] != 0 ? 1 : 0;
      if (e[x] != 0) points.emplace_back(x, y);
    }
  }
  std::mt19937 rng(o.seed);
  for (std::size_t i = points.size(); i > 1; --i) {  // Fisher-Yates, repeatable on any library
    const std::size_t j = rng() % i;
    std::swap(points[i - 1], points[j]);
  }

  auto vote = [&](const cv::Point& p, int delta, int* best_t) {
    int best = 0;
    for (int t = 0; t < nt; ++t) {
      const int r = static_cast<int>(std::lround(p.x * cs[static_cast<std::size_t>(t)] +
                                                 p.y * sn[static_cast<std::size_t>(t)])) + r_off;
      std::int32_t& a = acc[static_cast<std::size_t>(t) * static_cast<std::size_t>(nr) + static_cast<std::size_t>(r)];
      a += delta;
      if (a > best) best = a, *best_t = t;
    }
    return best;
  };
  auto in_bounds = [&](int x, int y) { return x >= 0 && y >= 0 && x < w && y < h; };

  std::vector<HoughSegment> segments;
  for (const cv::Point& p : points) {
    if (mask.at<std::uint8_t>(p) == 0) continue;
    int best_t = -1;
    const int best = vote(p, +1, &best_t);
    mask.at<std::uint8_t>(p) = 2;
    if (best < o.min_votes) continue;

    const double theta = thetas[static_cast<std::size_t>(best_t)];
    const Eigen::Vector2d dir(-std::sin(theta), std::cos(theta));
    const bool x_major = std::abs(dir.x()) >= std::abs(dir.y());
    const double step_len = 1.0 / std::max(std::abs(dir.x()), std::abs(dir.y()));
    const int max_gap_steps = static_cast<int>(std::ceil(o.max_gap_px / step_len));
    const Eigen::Vector2d start(p.x, p.y);
    // Visits the (up to) three pixels across the walk at q; returns whether one is an edge.
    auto probe = [&](const Eigen::Vector2d& q, bool clear) {
      const int xi = static_cast<int>(std::lround(q.x())), yi = static_cast<int>(std::lround(q.y()));
      bool hit = false;
      for (const int off : {0, -1, 1}) {
        const int x = x_major ? xi : xi + off, y = x_major ? yi + off : yi;
        if (!in_bounds(x, y)) continue;
        std::uint8_t& m = mask.at<std::uint8_t>(y, x);
        if (m == 0) continue;
        hit = true;
        if (clear) {
          if (m == 2) {
            int unused = 0;
            vote({x, y}, -1, &unused);
          }
          m = 0;
        }
      }
      return hit;
    };
    Eigen::Vector2d ends[2];
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d step = (k == 0 ? -step_len : step_len) * dir;
      Eigen::Vector2d q = start, last = start;
      int gap = 0;
      while (true) {
        q += step;
        if (!in_bounds(static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y())))) break;
        if (probe(q, false)) {
          gap = 0;
          last = q;
        } else if (++gap > max_gap_steps) {
          break;
        }
      }
      ends[k] = last;
    }
    const double length = (ends[1] - ends[0]).norm();
    if (length < o.min_length_px) continue;
    // Consume the segment's points.
    const int n_steps = static_cast<int>(std::lround(length / step_len));
    for (int s = 0; s <= n_steps; ++s) probe(ends[0] + (s * step_len) * dir, true);
    segments.push_back({ends[0], ends[1], best});
    if (static_cast<int>(segments.size()) >= o.max_candidates) break;
  }
  return segments;
}

struct Candidate {
  ExtractedLine line;
  double strength = 0;  // total edge weight (refined) or votes (unrefined)
  bool merged = false;
};

}  // namespace

cv::Mat to_grey8(const cv::Mat& image, const std::string& who) {
  if (image.empty()) throw Error(who + ": the image is empty");
  if (image.depth() != CV_8U) throw Error(who + ": expected an 8-bit image (grey, BGR or BGRA)");
  if (image.channels() == 1) return image;
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  } else {
    throw Error(who + ": expected 1, 3 or 4 channels, not " + std::to_string(image.channels()));
  }
  return grey;
}

double angle_mod_pi(double angle_rad) {
  double a = std::fmod(angle_rad, kPi);
  if (a < 0.0) a += kPi;
  if (a >= kPi) a -= kPi;
  return a;
}

double angle_difference_mod_pi(double a_rad, double b_rad) {
  const double d = angle_mod_pi(a_rad - b_rad);
  return std::min(d, kPi - d);
}

void LineExtractorOptions::check() const {
  const std::string who = "line extractor options: ";
  if (!(blur_sigma_px >= 0.0 && blur_sigma_px <= 20.0)) throw Error(who + "blur_sigma_px must be in [0, 20]");
  if (!(canny_low >= 0.0 && canny_high >= canny_low)) throw Error(who + "need 0 <= canny_low <= canny_high");
  if (!(hough_angle_step_rad >= 1e-4 * kDeg && hough_angle_step_rad <= 10.0 * kDeg)) {
    throw Error(who + "hough_angle_step_rad must be in [1e-4, 10] deg");
  }
  if (!(full_search_angle_step_rad >= 0.01 * kDeg && full_search_angle_step_rad <= 10.0 * kDeg)) {
    throw Error(who + "full_search_angle_step_rad must be in [0.01, 10] deg");
  }
  if (!(hough_rho_step_px >= 0.1 && hough_rho_step_px <= 10.0)) throw Error(who + "hough_rho_step_px must be in [0.1, 10]");
  if (min_votes < 2) throw Error(who + "min_votes must be >= 2");
  if (!(min_length_px >= 2.0)) throw Error(who + "min_length_px must be >= 2");
  if (!(max_gap_px >= 0.0)) throw Error(who + "max_gap_px must be >= 0");
  if (max_candidates < 1) throw Error(who + "max_candidates must be >= 1");
  if (!(merge_angle_rad >= 0.0 && merge_distance_px >= 0.0)) throw Error(who + "merge thresholds must be >= 0");
  refinement.check();
}

LineExtraction extract_lines(const cv::Mat& image, const LineSearch& search,
                             const LineExtractorOptions& options) {
  const std::string who = "line extraction";
  options.check();
  const cv::Mat grey = to_grey8(image, who);
  if (!(search.angle_tolerance_rad > 0.0 && search.angle_tolerance_rad < kPi / 2)) {
    throw Error(who + ": angle tolerance must be in (0, 90) deg");
  }
  if (search.max_lines < 1) throw Error(who + ": max_lines must be >= 1");
  if (!(search.max_offset_px > 0.0)) throw Error(who + ": max_offset_px must be > 0");
  if (search.expected_angle_rad && !std::isfinite(*search.expected_angle_rad)) {
    throw Error(who + ": the expected angle is not finite");
  }
  const cv::Rect all(0, 0, grey.cols, grey.rows);
  if (search.roi.width < 0 || search.roi.height < 0) {
    throw Error(who + ": roi " + rect_text(search.roi) + " has a negative size");
  }
  const cv::Rect roi = search.roi.empty() ? all : (search.roi & all);
  if (roi.empty()) {
    throw Error(who + ": roi " + rect_text(search.roi) + " lies outside the " + std::to_string(grey.cols) +
                " x " + std::to_string(grey.rows) + " image");
  }
  LineExtraction out;
  const std::string where = "in roi " + rect_text(roi);
  if (std::min(roi.width, roi.height) < 3 || std::hypot(roi.width, roi.height) < options.min_length_px) {
    out.failure = "roi " + rect_text(roi) + " is too small for a line of " + fixed(options.min_length_px, 0) + " px";
    return out;
  }

  // Canny on the (lightly blurred) region, and the refinement below on that region blurred (the
  // blur lowers the angle noise of the fit, within issue 5's targets) with the raw frame around it.
  // Both work on a copy of the region and the margin they read: the blur used to be written into a
  // view of the caller's frame, so that the frame itself was blurred there and every later search
  // over that region saw it blurred once more, and found other lines.
  const int margin = static_cast<int>(std::ceil(options.refinement.half_width_px)) + 3;
  const int reach = margin + static_cast<int>(std::ceil(4.0 * options.blur_sigma_px)) + 1;
  const cv::Rect work = cv::Rect(roi.x - reach, roi.y - reach, roi.width + 2 * reach, roi.height + 2 * reach) & all;
  cv::Mat frame(grey.size(), CV_8UC1);  // only `work` is written and read (the rest is never touched)
  grey(work).copyTo(frame(work));
  cv::Mat blurred = frame(roi), edges;
  if (options.blur_sigma_px > 0.0) {
    cv::GaussianBlur(blurred, blurred, cv::Size(), options.blur_sigma_px, options.blur_sigma_px, cv::BORDER_REPLICATE);
  }
  cv::Canny(blurred, edges, options.canny_low, options.canny_high, 3, true);
  const int n_edges = cv::countNonZero(edges);
  if (n_edges < options.min_votes) {
    out.failure = "no edges " + where + ": " + std::to_string(n_edges) + " Canny edge pixels (thresholds " +
                  fixed(options.canny_low, 0) + "/" + fixed(options.canny_high, 0) + ")";
    return out;
  }

  // The Hough angles (normal angle theta = line angle + 90 deg).
  std::optional<double> expected_angle = search.expected_angle_rad;
  if (!expected_angle && search.expected_line) expected_angle = search.expected_line->angle();
  std::vector<double> thetas;
  std::string window;
  if (expected_angle) {
    const double theta0 = *expected_angle + kPi / 2;
    const int k = static_cast<int>(std::ceil(search.angle_tolerance_rad / options.hough_angle_step_rad - 1e-9));
    for (int i = -k; i <= k; ++i) thetas.push_back(theta0 + i * options.hough_angle_step_rad);
    window = "within " + fixed(search.angle_tolerance_rad / kDeg, 2) + " deg of " +
             fixed(*expected_angle / kDeg, 2) + " deg";
  } else {
    const int n = static_cast<int>(std::ceil(kPi / options.full_search_angle_step_rad - 1e-9));
    for (int i = 0; i < n; ++i) thetas.push_back(i * kPi / n);
    window = "at any angle";
  }
  const std::vector<HoughSegment> segments = probabilistic_hough(edges, thetas, options);
  if (segments.empty()) {
    out.failure = "no line " + where + " " + window + ": " + std::to_string(n_edges) +
                  " edge pixels, no Hough segment of >= " + std::to_string(options.min_votes) + " votes and >= " +
                  fixed(options.min_length_px, 0) + " px";
    return out;
  }

  // Refinement of each segment on the raw image's gradient around it.
  const Eigen::Vector2d offset(roi.x, roi.y);
  auto refine = [&](const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, const Line2d& initial,
                    Candidate* c, std::string* why) {
    if (!options.refine) {
      c->line.line = initial;
      c->line.p1 = initial.project(p1);
      c->line.p2 = initial.project(p2);
      c->line.rms_residual_px = 0.0;
      return true;
    }
    const cv::Rect box(cv::Point(static_cast<int>(std::floor(std::min(p1.x(), p2.x()))) - margin,
                                 static_cast<int>(std::floor(std::min(p1.y(), p2.y()))) - margin),
                       cv::Point(static_cast<int>(std::ceil(std::max(p1.x(), p2.x()))) + margin + 1,
                                 static_cast<int>(std::ceil(std::max(p1.y(), p2.y()))) + margin + 1));
    const GradientField field = make_gradient_field(frame, box & work);
    const EdgeRefinement r = refine_edge_line(field, initial, p1, p2, options.refinement);
    if (!r.ok()) {
      *why = r.failure;
      return false;
    }
    const double length = (r.p2 - r.p1).norm();
    c->line.line = r.line;
    c->line.p1 = r.p1;
    c->line.p2 = r.p2;
    c->line.rms_residual_px = r.rms_residual_px;
    // Confidence: the share of the segment with edge support, times a contrast-to-noise factor
    // (from the profile fit: 0.5 at a contrast of 5 noise sigmas), discounted for a scattered fit
    // (station residuals of 1 px halve it) and for a short segment.
    double cnr_factor = 1.0;
    if (r.profile_fitted) {
      const double cnr = r.contrast / std::max(r.grey_noise, 0.5);
      cnr_factor = cnr * cnr / (cnr * cnr + 25.0);
    }
    const double rms_factor = 1.0 / (1.0 + r.rms_residual_px * r.rms_residual_px);
    const double length_factor = std::min(1.0, length / (2.0 * options.min_length_px));
    c->line.confidence = std::clamp(r.coverage * cnr_factor * rms_factor * length_factor, 0.0, 1.0);
    c->strength = r.total_weight;
    return true;
  };

  std::vector<Candidate> candidates;
  std::string last_refine_failure;
  for (const HoughSegment& s : segments) {
    const Eigen::Vector2d p1 = s.p1 + offset, p2 = s.p2 + offset;
    if ((p2 - p1).norm() < 1.0) continue;
    Candidate c;
    if (!options.refine) {
      const double length = (p2 - p1).norm();
      c.line.confidence = std::clamp(s.votes / length, 0.0, 1.0) * std::min(1.0, length / (2.0 * options.min_length_px));
      c.strength = s.votes;
    }
    if (refine(p1, p2, Line2d::through_points(p1, p2), &c, &last_refine_failure)) candidates.push_back(c);
  }
  if (candidates.empty()) {
    out.failure = std::to_string(segments.size()) + " Hough segment(s) " + where + " " + window +
                  ", none refined: " + last_refine_failure;
    return out;
  }

  // Merge pieces of one edge: strongest first, each later one joins an earlier one it lies on.
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.strength > b.strength; });
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (candidates[i].merged) continue;
    for (std::size_t j = i + 1; j < candidates.size(); ++j) {
      Candidate& a = candidates[i];
      Candidate& b = candidates[j];
      if (b.merged) continue;
      if (angle_difference_mod_pi(a.line.line.angle(), b.line.line.angle()) > options.merge_angle_rad) continue;
      const Line2d& la = a.line.line;
      const bool on_a = std::abs(la.signed_distance(b.line.p1)) <= options.merge_distance_px &&
                        std::abs(la.signed_distance(b.line.p2)) <= options.merge_distance_px;
      if (!on_a) continue;
      b.merged = true;
      // The union of the two extents along a's line.
      const Eigen::Vector2d dir = la.direction();
      double lo = 1e300, hi = -1e300;
      for (const Eigen::Vector2d& p : {a.line.p1, a.line.p2, b.line.p1, b.line.p2}) {
        const double t = (la.project(p) - a.line.p1).dot(dir);
        lo = std::min(lo, t), hi = std::max(hi, t);
      }
      const Eigen::Vector2d q1 = a.line.p1 + lo * dir, q2 = a.line.p1 + hi * dir;
      Candidate joined;
      std::string why;
      if (!options.refine) {
        joined = a;
        joined.line.p1 = q1, joined.line.p2 = q2;
        joined.strength = a.strength + b.strength;
        a = joined;
      } else if (refine(q1, q2, la, &joined, &why)) {
        a = joined;
      }
    }
  }
  std::vector<Candidate> kept;
  for (const Candidate& c : candidates) {
    if (!c.merged) kept.push_back(c);
  }

  // Expectations: nearest the expected line first (dropping the far ones), else strongest first.
  if (search.expected_line) {
    const Line2d expected = Line2d::from_coefficients(search.expected_line->a, search.expected_line->b,
                                                      search.expected_line->c);
    std::vector<std::pair<double, Candidate>> near;
    double nearest = 1e300;
    for (const Candidate& c : kept) {
      const double d = 0.5 * (std::abs(expected.signed_distance(c.line.p1)) +
                              std::abs(expected.signed_distance(c.line.p2)));
      nearest = std::min(nearest, d);
      if (d <= search.max_offset_px) near.emplace_back(d, c);
    }
    if (near.empty()) {
      out.failure = std::to_string(kept.size()) + " line(s) " + where + " " + window + ", none within " +
                    fixed(search.max_offset_px, 1) + " px of the expected line (nearest at " + fixed(nearest, 1) +
                    " px)";
      return out;
    }
    std::stable_sort(near.begin(), near.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    kept.clear();
    for (auto& [d, c] : near) kept.push_back(c);
  }

  for (Candidate& c : kept) {
    if (static_cast<int>(out.lines.size()) >= search.max_lines) break;
    ExtractedLine l = c.line;
    bool flip = false;
    if (search.expected_line) {
      flip = l.line.normal().dot(search.expected_line->normal()) < 0.0;
    } else if (expected_angle) {
      flip = std::cos(l.line.angle() - *expected_angle) < 0.0;
    } else {
      const double a = l.line.angle();
      flip = !(a > -kPi / 2 && a <= kPi / 2);
    }
    if (flip) {
      l.line = l.line.flipped();
      std::swap(l.p1, l.p2);
    }
    out.lines.push_back(l);
  }
  return out;
}

}  // namespace loupe::tracking
