#include "calib/capture_rule.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::calib {
namespace {

std::string fmt(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c, d);
  return buf;
}

std::string size_text(cv::Size s) { return std::to_string(s.width) + " x " + std::to_string(s.height); }

double rad_to_deg(double rad) { return rad * 180.0 / CV_PI; }

// The pre-smoothing of the blur estimate (px); it is taken out in quadrature.
constexpr double kSmoothSigmaPx = 1.0;
// Below this white - black difference (grey levels) there are no edges worth measuring.
constexpr double kMinContrast = 8.0;

// erf's inverse on [0, 1) by Newton's method (erf is increasing and concave there).
double erf_inverse(double y) {
  double x = 0.5;
  for (int i = 0; i < 60; ++i) {
    const double step = (std::erf(x) - y) / (2.0 / std::sqrt(CV_PI) * std::exp(-x * x));
    x -= step;
    if (std::abs(step) < 1e-14) break;
  }
  return x;
}

// The q-quantile of values (reorders them).
double quantile(std::vector<float>& values, double q) {
  const auto k = static_cast<std::ptrdiff_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[static_cast<std::size_t>(k)];
}

}  // namespace

std::string to_string(CaptureRefusal refusal) {
  switch (refusal) {
    case CaptureRefusal::kNone: return "none";
    case CaptureRefusal::kNoBoard: return "no board";
    case CaptureRefusal::kPartialBoard: return "partial board";
    case CaptureRefusal::kNearBorder: return "near the border";
    case CaptureRefusal::kTilted: return "tilted too far";
    case CaptureRefusal::kMoving: return "moving";
    case CaptureRefusal::kBlurred: return "blurred";
    case CaptureRefusal::kTooSimilar: return "too similar";
  }
  return "unknown";
}

void CaptureRuleOptions::check() const {
  const auto need = [](bool ok, const std::string& what, double v) {
    if (!ok) throw Error("capture rule: " + what + ", got " + fmt("%g", v));
  };
  need(std::isfinite(still_s) && still_s >= 0, "still_s must be >= 0", still_s);
  need(std::isfinite(still_px) && still_px > 0, "still_px must be > 0", still_px);
  need(std::isfinite(min_distance) && min_distance >= 0, "min_distance must be >= 0", min_distance);
  need(std::isfinite(border_margin_px) && border_margin_px >= 0, "border_margin_px must be >= 0", border_margin_px);
  need(max_blur_sigma_px > 0, "max_blur_sigma_px must be > 0", max_blur_sigma_px);
  need(max_tilt_deg > 0 && max_tilt_deg <= 90, "max_tilt_deg must be in (0, 90]", max_tilt_deg);
}

BlurEstimate estimate_board_blur(const cv::Mat& grey, const std::vector<cv::Point2f>& corners, cv::Size pattern) {
  if (grey.empty() || grey.type() != CV_8UC1) throw Error("board blur: expected a non-empty 8-bit grey image");
  const OutsideCorners o = outside_corners(corners, pattern);
  std::vector<cv::Point2f> quad{o.up_left, o.up_right, o.down_right, o.down_left}, hull;
  cv::convexHull(quad, hull);
  // Enough margin around the board that smoothing and gradients see real pixels, not the ROI's edge.
  const int pad = static_cast<int>(std::ceil(4 * kSmoothSigmaPx)) + 2;
  const cv::Rect box = cv::boundingRect(hull);
  const cv::Rect roi =
      cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) & cv::Rect({0, 0}, grey.size());
  BlurEstimate e;
  if (roi.width < 3 || roi.height < 3) return e;
  cv::Mat smooth;
  grey(roi).convertTo(smooth, CV_32F);
  cv::GaussianBlur(smooth, smooth, cv::Size(0, 0), kSmoothSigmaPx);
  cv::Mat gx, gy;
  // Sobel / 8 is the central difference across the edge, averaged [1 2 1] / 4 along it.
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  cv::Mat mag;
  cv::magnitude(gx, gy, mag);
  cv::Mat mask = cv::Mat::zeros(roi.size(), CV_8U);
  std::vector<cv::Point> poly;
  for (const cv::Point2f& p : hull) {
    poly.emplace_back(cvRound((p.x - roi.x) * 16), cvRound((p.y - roi.y) * 16));
  }
  cv::fillConvexPoly(mask, poly, 255, cv::LINE_8, 4);

  std::vector<float> levels;
  for (int r = 0; r < mask.rows; ++r) {
    for (int c = 0; c < mask.cols; ++c) {
      if (mask.at<uchar>(r, c)) levels.push_back(smooth.at<float>(r, c));
    }
  }
  if (levels.size() < 16) return e;
  const double black = quantile(levels, 0.05);
  e.contrast = quantile(levels, 0.95) - black;
  if (e.contrast < kMinContrast) return e;

  // Ridge pixels: gradient maxima across the edge (Canny's non-maximum suppression, 4 directions).
  const double floor_gradient = 0.02 * e.contrast;
  std::vector<float> ridge;
  const double tan22 = std::tan(CV_PI / 8);
  for (int r = 1; r + 1 < mask.rows; ++r) {
    for (int c = 1; c + 1 < mask.cols; ++c) {
      const float m = mag.at<float>(r, c);
      if (!mask.at<uchar>(r, c) || m < floor_gradient) continue;
      const float ax = std::abs(gx.at<float>(r, c)), ay = std::abs(gy.at<float>(r, c));
      int dr = 0, dc = 0;
      if (ay <= tan22 * ax) {
        dc = 1;
      } else if (ax <= tan22 * ay) {
        dr = 1;
      } else {
        dr = 1;
        dc = (gx.at<float>(r, c) * gy.at<float>(r, c) > 0) ? 1 : -1;
      }
      if (m >= mag.at<float>(r + dr, c + dc) && m >= mag.at<float>(r - dr, c - dc)) ridge.push_back(m);
    }
  }
  if (ridge.size() < 8) return e;
  // Drop weak maxima (noise, X-junctions) before taking the median of the edges' peaks.
  const double strong = 0.5 * quantile(ridge, 0.9);
  ridge.erase(std::remove_if(ridge.begin(), ridge.end(), [&](float m) { return m < strong; }), ridge.end());
  e.ridge_pixels = static_cast<int>(ridge.size());
  e.peak_gradient = quantile(ridge, 0.5);
  // The central difference of a step blurred by s at its centre is C/2 erf(1 / (s sqrt 2)); solved
  // for s, then the pre-smoothing removed in quadrature.
  const double y = 2 * e.peak_gradient / e.contrast;
  const double total = y >= 1 ? 0.0 : 1.0 / (std::sqrt(2.0) * erf_inverse(y));
  e.sigma_px = std::sqrt(std::max(0.0, total * total - kSmoothSigmaPx * kSmoothSigmaPx));
  return e;
}

double estimate_board_tilt_rad(const std::vector<cv::Point2f>& image_points,
                               const std::vector<cv::Point3f>& object_points) {
  if (image_points.size() != object_points.size()) {
    throw Error("board tilt: " + std::to_string(image_points.size()) + " image points but " +
                std::to_string(object_points.size()) + " board points");
  }
  if (image_points.size() < 3) throw Error("board tilt: at least 3 points needed, got " + std::to_string(image_points.size()));
  const double n = static_cast<double>(image_points.size());
  cv::Point2d mu(0, 0), mb(0, 0);
  double extent = 0;
  for (std::size_t i = 0; i < image_points.size(); ++i) {
    mu += cv::Point2d(image_points[i]);
    mb += cv::Point2d(object_points[i].x, object_points[i].y);
    extent = std::max({extent, std::abs(double(object_points[i].x)), std::abs(double(object_points[i].y))});
  }
  mu /= n;
  mb /= n;
  for (std::size_t i = 0; i < object_points.size(); ++i) {
    if (std::abs(object_points[i].z) > 1e-6 * std::max(1.0, extent)) {
      throw Error("board tilt: board point " + std::to_string(i) + " is off the board plane (z = " +
                  fmt("%g", object_points[i].z) + ")");
    }
  }
  // Least squares A = (U^T B)(B^T B)^-1 over the centred points.
  cv::Matx22d ub = cv::Matx22d::zeros(), bb = cv::Matx22d::zeros();
  for (std::size_t i = 0; i < image_points.size(); ++i) {
    const cv::Vec2d u(image_points[i].x - mu.x, image_points[i].y - mu.y);
    const cv::Vec2d b(object_points[i].x - mb.x, object_points[i].y - mb.y);
    ub += u * b.t();
    bb += b * b.t();
  }
  const double det = cv::determinant(bb);
  if (!(det > 1e-12 * (bb(0, 0) + bb(1, 1)) * (bb(0, 0) + bb(1, 1)))) {
    throw Error("board tilt: the board points are all on one line");
  }
  const cv::Matx22d a = ub * bb.inv();
  // Singular values of a 2 x 2 matrix from its Frobenius norm and determinant.
  const double t = a(0, 0) * a(0, 0) + a(0, 1) * a(0, 1) + a(1, 0) * a(1, 0) + a(1, 1) * a(1, 1);
  const double d = std::abs(cv::determinant(a));
  const double root = std::sqrt(std::max(0.0, t * t - 4 * d * d));
  const double s1 = std::sqrt((t + root) / 2);
  const double s2 = d / s1;
  if (!(s1 > 0) || !std::isfinite(s1)) throw Error("board tilt: the image points are all in one place");
  return std::acos(std::clamp(s2 / s1, 0.0, 1.0));
}

CaptureRule::CaptureRule(cv::Size pattern, cv::Size image_size, const CaptureRuleOptions& options)
    : pattern_(pattern), image_size_(image_size), options_(options) {
  options_.check();
  if (pattern.width < 2 || pattern.height < 2) {
    throw Error("capture rule: the pattern must have at least 2 x 2 inner corners, got " + size_text(pattern));
  }
  if (image_size.width <= 0 || image_size.height <= 0) {
    throw Error("capture rule: image size must be positive, got " + size_text(image_size));
  }
}

void CaptureRule::keep(const BoardViewParams& params) { kept_.push_back(params); }

void CaptureRule::drop(std::size_t index) {
  if (index >= kept_.size()) {
    throw Error("capture rule: no kept view " + std::to_string(index) + " to drop (" + std::to_string(kept_.size()) +
                " kept)");
  }
  kept_.erase(kept_.begin() + static_cast<std::ptrdiff_t>(index));
}

CaptureDecision CaptureRule::feed(double time_s, const cv::Mat& grey, const BoardDetection& detection, bool force) {
  if (!std::isfinite(time_s)) throw Error("capture rule: frame time is not finite");
  if (last_time_s_ && time_s < *last_time_s_) {
    throw Error("capture rule: frame time went backwards (" + fmt("%.3f s after %.3f s", time_s, *last_time_s_) + ")");
  }
  if (grey.type() != CV_8UC1 || grey.size() != image_size_) {
    throw Error("capture rule: expected an 8-bit grey image of " + size_text(image_size_) + ", got " +
                size_text(grey.size()) + " of type " + cv::typeToString(grey.type()));
  }
  if (detection.object_points.size() != detection.image_points.size()) {
    throw Error("capture rule: detection has " + std::to_string(detection.image_points.size()) +
                " image points but " + std::to_string(detection.object_points.size()) + " board points");
  }
  last_time_s_ = time_s;
  CaptureDecision out;
  const auto refuse = [&](CaptureRefusal why, const std::string& message) {
    out.refusal = why;
    out.message = to_string(why) + ": " + message;
    return out;
  };
  const std::vector<cv::Point2f>& corners = detection.image_points;
  if (!detection.found || corners.empty()) {
    previous_.clear();
    return refuse(CaptureRefusal::kNoBoard,
                  detection.failure_reason.empty() ? "bring the board into view" : detection.failure_reason);
  }
  const std::size_t expected = static_cast<std::size_t>(pattern_.area());
  if (corners.size() != expected) {
    previous_.clear();
    return refuse(CaptureRefusal::kPartialBoard, std::to_string(corners.size()) + " of " + std::to_string(expected) +
                                                     " corners seen: show the whole board");
  }

  // Measurements that are cheap come first, for every frame with the whole board.
  if (!previous_.empty()) {
    double sum = 0;
    for (std::size_t i = 0; i < corners.size(); ++i) sum += cv::norm(corners[i] - previous_[i]);
    out.motion_px = sum / static_cast<double>(corners.size());
    if (out.motion_px > options_.still_px) still_since_s_ = time_s;
  } else {
    still_since_s_ = time_s;
  }
  previous_ = corners;
  out.still_for_s = time_s - still_since_s_;
  out.params = board_view_params(corners, pattern_, image_size_);
  out.has_params = true;
  for (std::size_t i = 0; i < kept_.size(); ++i) {
    const double d = params_distance(out.params, kept_[i]);
    if (!out.nearest_view || d < out.nearest_distance) {
      out.nearest_view = i;
      out.nearest_distance = d;
    }
  }
  out.tilt_rad = estimate_board_tilt_rad(corners, detection.object_points);

  // Border: the corner closest to an edge.
  const double m = options_.border_margin_px;
  double closest = std::numeric_limits<double>::infinity();
  std::size_t which = 0;
  const char* side = "";
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const double gaps[4] = {corners[i].x, image_size_.width - 1 - corners[i].x, corners[i].y,
                            image_size_.height - 1 - corners[i].y};
    static const char* const kSides[4] = {"left", "right", "top", "bottom"};
    for (int k = 0; k < 4; ++k) {
      if (gaps[k] < closest) {
        closest = gaps[k];
        which = i;
        side = kSides[k];
      }
    }
  }
  if (closest < m) {
    return refuse(CaptureRefusal::kNearBorder,
                  "corner " + std::to_string(which) + fmt(" at (%.1f, %.1f) is %.1f px from the ", corners[which].x,
                                                          corners[which].y, closest) +
                      side + " edge (keep " + fmt("%g", m) + " px clear): move the board inwards");
  }
  const double tilt_deg = rad_to_deg(out.tilt_rad);
  if (tilt_deg > options_.max_tilt_deg) {
    return refuse(CaptureRefusal::kTilted, fmt("%.1f deg, more than %g deg: the board leaves the depth of field; "
                                               "tilt it back",
                                               tilt_deg, options_.max_tilt_deg));
  }
  if (!force) {
    if (out.motion_px > options_.still_px) {
      return refuse(CaptureRefusal::kMoving, fmt("corners moved %.1f px since the last frame (still is <= %g px): "
                                                 "hold the board still",
                                                 out.motion_px, options_.still_px));
    }
    if (out.still_for_s < options_.still_s) {
      return refuse(CaptureRefusal::kMoving,
                    fmt("still for %.1f s of %g s: hold the board still", out.still_for_s, options_.still_s));
    }
  }
  const BlurEstimate blur = estimate_board_blur(grey, corners, pattern_);
  out.blur_sigma_px = blur.sigma_px;
  if (!std::isfinite(blur.sigma_px)) {
    return refuse(CaptureRefusal::kBlurred, fmt("no edges to measure on the board (white - black %.0f grey levels): "
                                                "check focus and lighting",
                                                blur.contrast));
  }
  if (blur.sigma_px > options_.max_blur_sigma_px) {
    return refuse(CaptureRefusal::kBlurred, fmt("edges blurred by sigma %.1f px, more than %g px: focus, or hold "
                                                "the board still",
                                                blur.sigma_px, options_.max_blur_sigma_px));
  }
  if (!force && out.nearest_view && out.nearest_distance < options_.min_distance) {
    return refuse(CaptureRefusal::kTooSimilar,
                  "distance " + fmt("%.3f", out.nearest_distance) + " to kept view " +
                      std::to_string(*out.nearest_view + 1) + fmt(" is below %g (short by %.3f): move, turn or tilt "
                                                                  "the board to a new place",
                                                                  options_.min_distance,
                                                                  options_.min_distance - out.nearest_distance));
  }
  kept_.push_back(out.params);
  out.capture = true;
  out.message = "kept view " + std::to_string(kept_.size()) +
                fmt(" (X %.2f, Y %.2f, Size %.2f, Skew %.2f)", out.params.x, out.params.y, out.params.size,
                    out.params.skew) +
                (force ? " (manual)" : "");
  return out;
}

}  // namespace loupe::calib
