#include "tracking/edge_refinement.h"

#include <algorithm>
#include <cmath>
#include <Eigen/Cholesky>
#include <cstdint>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "core/error.h"

namespace loupe::tracking {
namespace {

struct Station {
  double w = 0, wx = 0, wy = 0;
};

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z * (1.0 / std::numbers::sqrt2)); }
double normal_pdf(double z) { return std::exp(-0.5 * z * z) * 0.5 * std::numbers::inv_sqrtpi * std::numbers::sqrt2; }

struct ProfileFit {
  Line2d line;
  double width = 0, contrast = 0, noise = 0;
};

// The edge-profile fit (see the header): Gauss-Newton on the grey values of the band around
// `line` between its points s1 and s2 (already on the line). Returns nullopt when the band has
// too few pixels, the normal equations are singular, or the fit ends outside sane bounds.
std::optional<ProfileFit> fit_edge_profile(const GradientField& field, const Line2d& line,
                                           const Eigen::Vector2d& s1, const Eigen::Vector2d& s2,
                                           double t_start, double t_end, int polarity,
                                           const EdgeRefinementOptions& o) {
  if (field.grey.empty() || field.grey.size() != field.gx.size() || field.grey.type() != CV_8UC1) {
    return std::nullopt;
  }
  const double hw = o.half_width_px, flat = hw - o.taper_px;
  const Eigen::Vector2d n0 = line.normal();
  const double length = (s2 - s1).norm();
  const Eigen::Vector2d e = (s2 - s1) / length;
  const Eigen::Vector2d mid = s1 + 0.5 * (t_start + t_end) * e;
  const double half = 0.5 * (t_end - t_start);

  // The band's pixels: position relative to mid, along-line coordinate in [-1, 1], taper, value.
  struct Px {
    double x, y, t, taper, value;
  };
  std::vector<Px> px;
  const cv::Rect rect(field.origin, field.grey.size());
  double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
  for (const double t : {t_start, t_end}) {
    for (const double d : {-hw, hw}) {
      const Eigen::Vector2d q = s1 + t * e + d * n0;
      lo_x = std::min(lo_x, q.x()), hi_x = std::max(hi_x, q.x());
      lo_y = std::min(lo_y, q.y()), hi_y = std::max(hi_y, q.y());
    }
  }
  const int x0 = std::max(rect.x, static_cast<int>(std::floor(lo_x)));
  const int x1 = std::min(rect.x + rect.width - 1, static_cast<int>(std::ceil(hi_x)));
  const int y0 = std::max(rect.y, static_cast<int>(std::floor(lo_y)));
  const int y1 = std::min(rect.y + rect.height - 1, static_cast<int>(std::ceil(hi_y)));
  double sum_lo = 0, sum_hi = 0;
  int n_lo = 0, n_hi = 0;
  for (int y = y0; y <= y1; ++y) {
    const std::uint8_t* row = field.grey.ptr<std::uint8_t>(y - rect.y);
    for (int x = x0; x <= x1; ++x) {
      const double dx = x - mid.x(), dy = y - mid.y();
      const double d = n0.x() * dx + n0.y() * dy;
      const double ad = std::abs(d);
      if (ad > hw) continue;
      const double t = e.x() * dx + e.y() * dy;
      if (std::abs(t) > half) continue;
      double taper = 1.0;
      if (ad > flat) {
        const double c = std::cos(0.5 * std::numbers::pi * (ad - flat) / o.taper_px);
        taper = c * c;
      }
      const double v = row[x - rect.x];
      px.push_back({dx, dy, t / half, taper, v});
      if (d < -0.6 * hw) sum_lo += v, ++n_lo;
      if (d > 0.6 * hw) sum_hi += v, ++n_hi;
    }
  }
  if (px.size() < 50 || n_lo < 10 || n_hi < 10) return std::nullopt;

  // Parameters: theta (normal angle), c (offset from mid), L, R, L_t, R_t, log s.
  using Vec7 = Eigen::Matrix<double, 7, 1>;
  using Mat7 = Eigen::Matrix<double, 7, 7>;
  Vec7 p;
  p << std::atan2(n0.y(), n0.x()), 0.0, sum_lo / n_lo, sum_hi / n_hi, 0.0, 0.0, std::log(1.2);
  if ((p[3] - p[2]) * polarity <= 0.0) return std::nullopt;  // no step of the expected polarity

  auto evaluate = [&](const Vec7& q, double huber_c, Mat7* jtj, Vec7* jtr, std::vector<double>* residuals) {
    const double ct = std::cos(q[0]), st = std::sin(q[0]), s = std::exp(q[6]);
    double cost = 0.0;
    if (jtj != nullptr) jtj->setZero(), jtr->setZero();
    for (const Px& a : px) {
      const double d = ct * a.x + st * a.y + q[1];
      const double along = -st * a.x + ct * a.y;  // d(d)/d(theta)
      const double z = d / s;
      const double phi = normal_cdf(z), pdf = normal_pdf(z);
      const double left = q[2] + q[4] * a.t, right = q[3] + q[5] * a.t;
      const double model = left * (1.0 - phi) + right * phi;
      const double r = a.value - model;
      if (residuals != nullptr) residuals->push_back(std::abs(r));
      // Huber weight times the band's taper.
      const double ar = std::abs(r);
      const double w = a.taper * (huber_c > 0.0 && ar > huber_c ? huber_c / ar : 1.0);
      cost += a.taper * (huber_c > 0.0 && ar > huber_c ? huber_c * (2.0 * ar - huber_c) : r * r);
      if (jtj == nullptr) continue;
      const double didd = (right - left) * pdf / s;
      Vec7 j;
      j << didd * along, didd, 1.0 - phi, phi, a.t * (1.0 - phi), a.t * phi, -didd * d;
      *jtj += w * j * j.transpose();
      *jtr += w * r * j;
    }
    return cost;
  };

  std::vector<double> residuals;
  residuals.reserve(px.size());
  double huber_c = 0.0, sigma = 0.0;
  for (int it = 0; it < o.profile_iterations; ++it) {
    residuals.clear();
    Mat7 jtj;
    Vec7 jtr;
    const double cost = evaluate(p, huber_c, &jtj, &jtr, &residuals);
    // Robust scale of the grey residuals for the next iteration's Huber weights.
    sigma = 1.4826 * median_of(residuals);
    const double next_c = o.profile_huber * std::max(sigma, 0.5);
    // Levenberg-Marquardt damping, backing off until the step lowers the cost.
    Vec7 step = Vec7::Zero();
    bool improved = false;
    for (double lambda = 1e-6; lambda < 1e3; lambda *= 10.0) {
      Mat7 a = jtj;
      a.diagonal() *= 1.0 + lambda;
      const Eigen::LDLT<Mat7> ldlt(a);
      if (ldlt.info() != Eigen::Success) return std::nullopt;
      step = ldlt.solve(jtr);
      if (!step.allFinite()) return std::nullopt;
      if (evaluate(p + step, huber_c, nullptr, nullptr, nullptr) <= cost) {
        improved = true;
        break;
      }
    }
    if (improved) p += step;
    const bool converged = !improved || (std::abs(step[1]) < 1e-5 && std::abs(step[0]) * half < 1e-5);
    huber_c = next_c;
    if (converged && it > 0) break;
  }
  const double s = std::exp(p[6]);
  if (!(s > 0.2 && s < 3.0 * hw) || !p.allFinite()) return std::nullopt;
  const Eigen::Vector2d n(std::cos(p[0]), std::sin(p[0]));
  ProfileFit out;
  out.line = Line2d::from_coefficients(n.x(), n.y(), p[1] - n.dot(mid));
  if (out.line.normal().dot(n0) < 0.0) out.line = out.line.flipped();
  out.width = s;
  out.contrast = std::abs(p[3] - p[2]);
  out.noise = sigma;
  return out;
}

}  // namespace

GradientField make_gradient_field(const cv::Mat& grey, const cv::Rect& region) {
  if (grey.empty() || grey.type() != CV_8UC1) {
    throw Error("gradient field: expected a non-empty 8-bit single-channel image");
  }
  const cv::Rect all(0, 0, grey.cols, grey.rows);
  const cv::Rect r = region.empty() ? all : (region & all);
  if (r.empty()) throw Error("gradient field: the region lies outside the image");
  GradientField field;
  field.origin = r.tl();
  field.grey = grey(r);
  // On a sub-matrix view Sobel reads the real pixels beyond the region where the image has them.
  const cv::Mat view = grey(r);
  cv::Sobel(view, field.gx, CV_32F, 1, 0, 3);
  cv::Sobel(view, field.gy, CV_32F, 0, 1, 3);
  return field;
}

void EdgeRefinementOptions::check() const {
  const std::string who = "edge refinement options: ";
  if (!(half_width_px >= 1.0 && half_width_px <= 50.0)) throw Error(who + "half_width_px must be in [1, 50]");
  if (!(taper_px >= 0.0 && taper_px < half_width_px)) throw Error(who + "taper_px must be in [0, half_width_px)");
  if (!(end_margin_px >= 0.0)) throw Error(who + "end_margin_px must be >= 0");
  if (iterations < 1 || iterations > 50) throw Error(who + "iterations must be in [1, 50]");
  if (!(outlier_threshold > 0.0)) throw Error(who + "outlier_threshold must be > 0");
  if (!(min_outlier_px >= 0.0)) throw Error(who + "min_outlier_px must be >= 0");
  if (!(min_station_weight >= 0.0 && min_station_weight < 1.0)) {
    throw Error(who + "min_station_weight must be in [0, 1)");
  }
  if (min_stations < 2) throw Error(who + "min_stations must be >= 2");
  if (profile_iterations < 1 || profile_iterations > 100) throw Error(who + "profile_iterations must be in [1, 100]");
  if (!(profile_huber > 0.0)) throw Error(who + "profile_huber must be > 0");
  if (!(profile_max_shift_px > 0.0)) throw Error(who + "profile_max_shift_px must be > 0");
}

EdgeRefinement refine_edge_line(const GradientField& gradient, const Line2d& initial,
                                const Eigen::Vector2d& p1, const Eigen::Vector2d& p2,
                                const EdgeRefinementOptions& options) {
  options.check();
  if (gradient.gx.empty() || gradient.gx.type() != CV_32FC1 || gradient.gy.size() != gradient.gx.size() ||
      gradient.gy.type() != CV_32FC1) {
    throw Error("edge refinement: the gradient field must be two CV_32F images of one size");
  }
  EdgeRefinement out;
  Line2d line = Line2d::from_coefficients(initial.a, initial.b, initial.c);
  const cv::Rect field_rect(gradient.origin, gradient.gx.size());
  const double hw = options.half_width_px;
  const double flat = hw - options.taper_px;

  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    const Eigen::Vector2d n = line.normal();
    const Eigen::Vector2d s1 = line.project(p1), s2 = line.project(p2);
    const double length = (s2 - s1).norm();
    const double t_start = options.end_margin_px, t_end = length - options.end_margin_px;
    const int n_stations = static_cast<int>(std::floor(t_end - t_start));
    if (n_stations < options.min_stations) {
      out.failure = "segment too short to refine (" + std::to_string(n_stations) + " stations of 1 px)";
      return out;
    }
    const Eigen::Vector2d e = (s2 - s1) / length;

    // Bounding box of the band, in image pixels, clipped to the gradient field.
    double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
    for (const double t : {t_start, t_end}) {
      for (const double d : {-hw, hw}) {
        const Eigen::Vector2d q = s1 + t * e + d * n;
        lo_x = std::min(lo_x, q.x()), hi_x = std::max(hi_x, q.x());
        lo_y = std::min(lo_y, q.y()), hi_y = std::max(hi_y, q.y());
      }
    }
    const int x0 = std::max(field_rect.x, static_cast<int>(std::floor(lo_x)));
    const int x1 = std::min(field_rect.x + field_rect.width - 1, static_cast<int>(std::ceil(hi_x)));
    const int y0 = std::max(field_rect.y, static_cast<int>(std::floor(lo_y)));
    const int y1 = std::min(field_rect.y + field_rect.height - 1, static_cast<int>(std::ceil(hi_y)));
    if (x0 > x1 || y0 > y1) {
      out.failure = "the segment lies outside the gradient field";
      return out;
    }

    // Stations of both polarities: the gradient component along n, positive part and negative part.
    std::vector<Station> pos(static_cast<std::size_t>(n_stations)), neg(pos.size());
    for (int y = y0; y <= y1; ++y) {
      const float* gxr = gradient.gx.ptr<float>(y - field_rect.y);
      const float* gyr = gradient.gy.ptr<float>(y - field_rect.y);
      for (int x = x0; x <= x1; ++x) {
        const double dx = x - s1.x(), dy = y - s1.y();
        const double d = n.x() * dx + n.y() * dy;
        const double ad = std::abs(d);
        if (ad > hw) continue;
        const double t = e.x() * dx + e.y() * dy - t_start;
        if (t < 0.0 || t >= n_stations) continue;
        double taper = 1.0;
        if (ad > flat) {
          const double c = std::cos(0.5 * std::numbers::pi * (ad - flat) / options.taper_px);
          taper = c * c;
        }
        const int xi = x - field_rect.x;
        const double gn = (gxr[xi] * n.x() + gyr[xi] * n.y()) * taper;
        Station& s = gn > 0.0 ? pos[static_cast<std::size_t>(t)] : neg[static_cast<std::size_t>(t)];
        const double w = std::abs(gn);
        s.w += w, s.wx += w * x, s.wy += w * y;
      }
    }
    double total_pos = 0.0, total_neg = 0.0;
    for (const Station& s : pos) total_pos += s.w;
    for (const Station& s : neg) total_neg += s.w;
    if (!(total_pos > 0.0 || total_neg > 0.0)) {
      out.failure = "no gradient along the segment";
      return out;
    }
    const int polarity = total_pos >= total_neg ? 1 : -1;
    const std::vector<Station>& st = polarity > 0 ? pos : neg;

    std::vector<double> weights_all;
    weights_all.reserve(st.size());
    for (const Station& s : st) weights_all.push_back(s.w);
    const double floor_weight = options.min_station_weight * median_of(weights_all);
    std::vector<Eigen::Vector2d> points;
    std::vector<double> weights;
    for (const Station& s : st) {
      if (s.w > 0.0 && s.w >= floor_weight) {
        points.emplace_back(s.wx / s.w, s.wy / s.w);
        weights.push_back(s.w);
      }
    }
    if (static_cast<int>(points.size()) < options.min_stations) {
      out.failure = "only " + std::to_string(points.size()) + " of " + std::to_string(n_stations) +
                    " stations have edge support";
      return out;
    }

    // Weighted TLS, then two rounds of robust rejection (MAD of the residuals).
    Line2d fit;
    std::vector<char> inlier(points.size(), 1);
    try {
      fit = Line2d::fit_total_least_squares(points, weights);
      for (int round = 0; round < 2; ++round) {
        std::vector<double> abs_res;
        abs_res.reserve(points.size());
        for (const auto& p : points) abs_res.push_back(std::abs(fit.signed_distance(p)));
        const double sigma = 1.4826 * median_of(abs_res);
        const double limit = std::max(options.outlier_threshold * sigma, options.min_outlier_px);
        std::vector<double> w2(weights.size());
        int kept = 0;
        for (std::size_t i = 0; i < points.size(); ++i) {
          inlier[i] = abs_res[i] <= limit ? 1 : 0;
          w2[i] = inlier[i] ? weights[i] : 0.0;
          kept += inlier[i];
        }
        if (kept < options.min_stations) {
          out.failure = "only " + std::to_string(kept) + " stations are consistent with one line";
          return out;
        }
        fit = Line2d::fit_total_least_squares(points, w2);
      }
    } catch (const Error& e) {
      out.failure = std::string("line fit failed: ") + e.what();
      return out;
    }
    if (fit.normal().dot(line.normal()) < 0.0) fit = fit.flipped();
    line = fit;

    // Statistics of this fit (the last iteration's are returned).
    double wsum = 0.0, wr2 = 0.0;
    int kept = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!inlier[i]) continue;
      const double r = line.signed_distance(points[i]);
      wsum += weights[i], wr2 += weights[i] * r * r;
      ++kept;
    }
    out.rms_residual_px = std::sqrt(wr2 / wsum);
    out.coverage = static_cast<double>(kept) / n_stations;
    out.total_weight = wsum;
    out.mean_gradient = wsum / kept;
    out.polarity = polarity;
    out.stations = kept;
  }
  if (options.profile_fit) {
    const Eigen::Vector2d s1 = line.project(p1), s2 = line.project(p2);
    const double length = (s2 - s1).norm();
    const auto fit = fit_edge_profile(gradient, line, s1, s2, options.end_margin_px,
                                      length - options.end_margin_px, out.polarity, options);
    // Accept it only when it stays near the centroid fit along the whole segment.
    if (fit && std::abs(fit->line.signed_distance(s1)) <= options.profile_max_shift_px &&
        std::abs(fit->line.signed_distance(s2)) <= options.profile_max_shift_px) {
      line = fit->line;
      out.profile_fitted = true;
      out.edge_width_px = fit->width;
      out.contrast = fit->contrast;
      out.grey_noise = fit->noise;
    }
  }
  out.line = line;
  out.p1 = line.project(p1);
  out.p2 = line.project(p2);
  return out;
}

}  // namespace loupe::tracking
