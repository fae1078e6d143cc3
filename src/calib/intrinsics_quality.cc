#include "calib/intrinsics_quality.h"

#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace loupe::calib {
namespace {

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

// sigma_multiplier * sigma / |value|; a fixed parameter (sigma 0) is determined whatever its value.
double relative_interval(double multiplier, double sigma, double value) {
  if (sigma == 0) return 0;
  return multiplier * sigma / std::abs(value);
}

bool undetermined(double multiplier, double sigma, double value) { return multiplier * sigma > std::abs(value); }

// What helps when a criterion fails.
std::string hint(const std::string& name) {
  if (name == "rms") return "check the detections, or drop the views with the largest errors";
  if (name == "fx" || name == "fy") return "add views with the board tilted (about both axes)";
  return "add views near the image corners, tilted";
}

std::string term(const char* name, double value, double sigma, double multiplier) {
  return std::string(name) + " = " + fmt("%.3g +- %.2g", value, multiplier * sigma);
}

}  // namespace

void IntrinsicsQualityOptions::check() const {
  if (min_views < 1) throw Error("intrinsics quality: min_views must be >= 1, got " + std::to_string(min_views));
  if (!(max_rms_px > 0)) throw Error("intrinsics quality: max_rms_px must be > 0, got " + fmt("%g", max_rms_px));
  if (!(sigma_multiplier > 0)) {
    throw Error("intrinsics quality: sigma_multiplier must be > 0, got " + fmt("%g", sigma_multiplier));
  }
  if (!(max_relative_interval > 0)) {
    throw Error("intrinsics quality: max_relative_interval must be > 0, got " + fmt("%g", max_relative_interval));
  }
}

std::string QualityCriterion::describe() const {
  std::string s;
  if (name == "views") {
    s = fmt("views: %.0f (at least %.0f)", value, limit);
  } else if (name == "rms") {
    s = fmt("rms: %.3f px (below %g px)", value, limit);
  } else {
    s = name + fmt(": 1.96 sigma = %.2f %% of ", 100 * value) + name + fmt(" (below %g %%)", 100 * limit);
  }
  return s + (pass ? ": pass" : ": FAIL");
}

IntrinsicsQuality intrinsics_quality(const IntrinsicsCalibration& c, const IntrinsicsQualityOptions& options) {
  options.check();
  const double k = options.sigma_multiplier;
  IntrinsicsQuality q;
  const double views = static_cast<double>(c.rvecs.size());
  q.criteria.push_back({"views", views, static_cast<double>(options.min_views), views >= options.min_views});
  q.criteria.push_back({"rms", c.rms_px, options.max_rms_px, c.rms_px < options.max_rms_px});
  const IntrinsicsStdDeviations& sd = c.std_deviations;
  const struct {
    const char* name;
    double sigma, value;
  } params[] = {{"fx", sd.fx, c.camera_matrix(0, 0)},
                {"fy", sd.fy, c.camera_matrix(1, 1)},
                {"cx", sd.cx, c.camera_matrix(0, 2)},
                {"cy", sd.cy, c.camera_matrix(1, 2)}};
  for (const auto& p : params) {
    const double r = relative_interval(k, p.sigma, p.value);
    q.criteria.push_back({p.name, r, options.max_relative_interval, r < options.max_relative_interval});
  }
  q.ready = true;
  for (const QualityCriterion& cr : q.criteria) {
    if (cr.pass) continue;
    q.ready = false;
    if (cr.name == "views") {
      q.reason = fmt("views: %.0f of %.0f: capture %.0f more", cr.value, cr.limit, cr.limit - cr.value);
    } else {
      q.reason = cr.describe() + ": " + hint(cr.name);
    }
    break;
  }
  if (q.ready) {
    q.reason = fmt("ready: %.0f views, RMS %.2f px, fx fy cx cy within %g %%", views, c.rms_px,
                   100 * options.max_relative_interval);
  }
  return q;
}

std::vector<IntrinsicsAdvice> advise_intrinsics_options(const CoverageBars& coverage, const IntrinsicsCalibration& c,
                                                        const IntrinsicsAdviceOptions& options) {
  const double fx = c.camera_matrix(0, 0), fy = c.camera_matrix(1, 1);
  if (!(fx > 0) || !(fy > 0)) throw Error("intrinsics advice: the calibration has no focal lengths (fx, fy <= 0)");
  const IntrinsicsCalibrationOptions used = IntrinsicsCalibrationOptions::from_opencv_flags(c.flags, fx / fy);
  const double k = options.sigma_multiplier;
  const IntrinsicsStdDeviations& sd = c.std_deviations;
  const auto dist = [&](std::size_t i) { return i < c.distortion.size() ? c.distortion[i] : 0.0; };
  const auto dist_sd = [&](std::size_t i) { return i < sd.distortion.size() ? sd.distortion[i] : 0.0; };
  const bool low_skew = coverage.skew.progress < options.low_skew_progress;
  const std::string skew_text = fmt("the Skew bar is at %.0f %% (below %.0f %%)", 100 * coverage.skew.progress,
                                    100 * options.low_skew_progress);
  std::vector<IntrinsicsAdvice> advice;

  // The distortion terms the data cannot see first: they trade off against the principal point,
  // which is often determined once they are held; the geometry last.
  if (!used.zero_tangent && undetermined(k, dist_sd(2), dist(2)) && undetermined(k, dist_sd(3), dist(3))) {
    IntrinsicsAdvice a{"zero_tangent = true", "", used};
    a.options.zero_tangent = true;
    a.reason = term("p1", dist(2), dist_sd(2), k) + ", " + term("p2", dist(3), dist_sd(3), k) +
               ": both not distinguishable from 0 (a lens centred on the sensor has none)";
    advice.push_back(a);
  }
  if (used.radial_terms == 3 && undetermined(k, dist_sd(4), dist(4))) {
    IntrinsicsAdvice a{"radial_terms = 2 (fix k3)", "", used};
    a.options.radial_terms = 2;
    a.reason = term("k3", dist(4), dist_sd(4), k) +
               ": not distinguishable from 0; a narrow field of view shows no sixth-order distortion";
    advice.push_back(a);
  }
  if (used.radial_terms == 6) {
    std::string undetermined_terms;
    for (std::size_t i = 5; i < 8; ++i) {
      if (undetermined(k, dist_sd(i), dist(i))) {
        const std::string name = "k" + std::to_string(i - 1);
        undetermined_terms += (undetermined_terms.empty() ? "" : ", ") + term(name.c_str(), dist(i), dist_sd(i), k);
      }
    }
    if (!undetermined_terms.empty()) {
      IntrinsicsAdvice a{"radial_terms = 3 (drop the rational model)", "", used};
      a.options.radial_terms = 3;
      a.reason = undetermined_terms + ": not distinguishable from 0";
      advice.push_back(a);
    }
  }
  if (!used.fix_aspect && low_skew) {
    IntrinsicsAdvice a{"fix_aspect = true, aspect_ratio = 1", "", used};
    a.options.fix_aspect = true;
    a.options.aspect_ratio = 1.0;
    a.reason = skew_text + fmt(": views this close to square-on do not separate fx from fy (fx / fy = %.4f now); "
                               "hold it at 1 (square pixels), as the microscope's depth of field allows little tilt",
                               fx / fy);
    advice.push_back(a);
  }
  const double rel_cx = relative_interval(k, sd.cx, c.camera_matrix(0, 2));
  const double rel_cy = relative_interval(k, sd.cy, c.camera_matrix(1, 2));
  if (!used.fix_principal_point && low_skew &&
      (rel_cx >= options.max_relative_interval || rel_cy >= options.max_relative_interval)) {
    IntrinsicsAdvice a{"fix_principal_point = true", "", used};
    a.options.fix_principal_point = true;
    a.reason = skew_text + fmt(" and the principal point is not determined (1.96 sigma: cx %.1f %%, cy %.1f %%); "
                               "hold it at the image centre",
                               100 * rel_cx, 100 * rel_cy);
    advice.push_back(a);
  }
  return advice;
}

}  // namespace loupe::calib
