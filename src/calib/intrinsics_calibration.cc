#include "calib/intrinsics_calibration.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/error.h"

namespace loupe::calib {
namespace {

bool all_finite(const cv::Mat& m) { return cv::checkRange(m); }

void check_views(const std::vector<CalibrationView>& views, cv::Size image_size) {
  if (image_size.width <= 0 || image_size.height <= 0) {
    throw Error("intrinsics calibration: image size must be positive, got " + std::to_string(image_size.width) +
                " x " + std::to_string(image_size.height));
  }
  if (views.empty()) throw Error("intrinsics calibration: no views to calibrate from");
  for (std::size_t i = 0; i < views.size(); ++i) {
    const CalibrationView& v = views[i];
    const std::string name = v.name.empty() ? "view " + std::to_string(i) : v.name;
    if (v.object_points.size() != v.image_points.size()) {
      throw Error(name + ": " + std::to_string(v.object_points.size()) + " object points but " +
                  std::to_string(v.image_points.size()) + " image points");
    }
    if (v.object_points.size() < 4) {
      throw Error(name + ": at least 4 correspondences needed, got " + std::to_string(v.object_points.size()));
    }
    for (std::size_t k = 0; k < v.image_points.size(); ++k) {
      const cv::Point2f& p = v.image_points[k];
      const cv::Point3f& q = v.object_points[k];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(q.x) || !std::isfinite(q.y) ||
          !std::isfinite(q.z)) {
        throw Error(name + ": point " + std::to_string(k) + " is not finite");
      }
    }
  }
}

}  // namespace

void IntrinsicsCalibrationOptions::check() const {
  if (radial_terms != 2 && radial_terms != 3 && radial_terms != 6) {
    throw Error("radial terms must be 2, 3 or 6, got " + std::to_string(radial_terms));
  }
  if (fix_aspect && !(aspect_ratio > 0.0 && std::isfinite(aspect_ratio))) {
    throw Error("aspect ratio (fx / fy) must be > 0, got " + std::to_string(aspect_ratio));
  }
  if (max_iterations < 1) throw Error("calibration iterations must be >= 1");
  if (!(epsilon > 0.0)) throw Error("calibration epsilon must be > 0");
}

int IntrinsicsCalibrationOptions::opencv_flags() const {
  int flags = 0;
  if (fix_aspect) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (zero_tangent) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
  if (radial_terms == 2) flags |= cv::CALIB_FIX_K3;
  if (radial_terms == 6) flags |= cv::CALIB_RATIONAL_MODEL;
  return flags;
}

IntrinsicsCalibrationOptions IntrinsicsCalibrationOptions::from_opencv_flags(int flags, double aspect_ratio) {
  IntrinsicsCalibrationOptions o;
  o.fix_aspect = (flags & cv::CALIB_FIX_ASPECT_RATIO) != 0;
  o.aspect_ratio = aspect_ratio;
  o.zero_tangent = (flags & cv::CALIB_ZERO_TANGENT_DIST) != 0;
  o.fix_principal_point = (flags & cv::CALIB_FIX_PRINCIPAL_POINT) != 0;
  const bool rational = (flags & cv::CALIB_RATIONAL_MODEL) != 0;
  const bool fix_k3 = (flags & cv::CALIB_FIX_K3) != 0;
  if (rational && fix_k3) throw Error("OpenCV flags " + std::to_string(flags) + ": RATIONAL_MODEL with FIX_K3");
  o.radial_terms = rational ? 6 : fix_k3 ? 2 : 3;
  int known = cv::CALIB_FIX_ASPECT_RATIO | cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_PRINCIPAL_POINT |
              cv::CALIB_FIX_K3 | cv::CALIB_RATIONAL_MODEL;
  // The sample adds FIX_K4 | FIX_K5, which only matter with the rational model.
  if (!rational) known |= cv::CALIB_FIX_K4 | cv::CALIB_FIX_K5 | cv::CALIB_FIX_K6;
  if ((flags & ~known) != 0) {
    std::ostringstream s;
    s << "OpenCV flags " << flags << ": unsupported bits 0x" << std::hex << (flags & ~known)
      << " (supported: FIX_ASPECT_RATIO, ZERO_TANGENT_DIST, FIX_PRINCIPAL_POINT, FIX_K3, RATIONAL_MODEL)";
    throw Error(s.str());
  }
  o.check();
  return o;
}

std::string IntrinsicsCalibrationOptions::describe_flags() const {
  std::string s;
  if (fix_aspect) {
    std::ostringstream r;
    r << "+fix_aspect_ratio(" << aspect_ratio << ")";
    s += r.str();
  }
  if (fix_principal_point) s += "+fix_principal_point";
  if (zero_tangent) s += "+zero_tangent_dist";
  if (radial_terms == 2) s += "+fix_k3";
  if (radial_terms == 6) s += "+rational_model";
  return s.empty() ? "none" : s;
}

PinholeIntrinsics IntrinsicsCalibration::intrinsics() const {
  for (std::size_t i = 5; i < distortion.size(); ++i) {
    if (distortion[i] != 0.0) {
      throw Error("intrinsics: the rational model's k4-k6 are not zero (k" + std::to_string(i - 1) + " = " +
                  std::to_string(distortion[i]) + "); PinholeIntrinsics holds only k1, k2, p1, p2, k3");
    }
  }
  PinholeIntrinsics in;
  in.fx = camera_matrix(0, 0);
  in.s = camera_matrix(0, 1);
  in.cx = camera_matrix(0, 2);
  in.fy = camera_matrix(1, 1);
  in.cy = camera_matrix(1, 2);
  for (std::size_t i = 0; i < 5 && i < distortion.size(); ++i) in.distortion[i] = distortion[i];
  return in;
}

std::vector<cv::Point2f> IntrinsicsCalibration::project(const std::vector<cv::Point3f>& object_points,
                                                        std::size_t view) const {
  LOUPE_CHECK(view < rvecs.size(), "view index out of range");
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object_points, rvecs[view], tvecs[view], cv::Mat(camera_matrix), distortion, projected);
  return projected;
}

IntrinsicsCalibration calibrate_intrinsics(const std::vector<CalibrationView>& views, cv::Size image_size,
                                           const IntrinsicsCalibrationOptions& options) {
  options.check();
  check_views(views, image_size);
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (const CalibrationView& v : views) {
    object_points.push_back(v.object_points);
    image_points.push_back(v.image_points);
  }
  IntrinsicsCalibration c;
  c.image_size = image_size;
  c.flags = options.opencv_flags();
  // Without CALIB_USE_INTRINSIC_GUESS OpenCV initialises K itself, except that FIX_ASPECT_RATIO
  // keeps the ratio fx / fy of the matrix passed in.
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  if (options.fix_aspect) K.at<double>(0, 0) = options.aspect_ratio;
  cv::Mat dist = cv::Mat::zeros(options.radial_terms == 6 ? 8 : 5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intrinsics, std_extrinsics, per_view;
  try {
    c.rms_px = cv::calibrateCamera(object_points, image_points, image_size, K, dist, rvecs, tvecs, std_intrinsics,
                                   std_extrinsics, per_view, c.flags,
                                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS,
                                                    options.max_iterations, options.epsilon));
  } catch (const cv::Exception& e) {
    throw Error("intrinsics calibration failed (OpenCV calibrateCamera): " + e.msg);
  }
  if (!all_finite(K) || !all_finite(dist) || !std::isfinite(c.rms_px)) {
    throw Error("intrinsics calibration failed: OpenCV returned non-finite values (degenerate views?)");
  }
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) c.camera_matrix(r, col) = K.at<double>(r, col);
  }
  // OpenCV may hand back more terms than the model has (thin prism, tilt): those are fixed at 0.
  const std::size_t terms = options.radial_terms == 6 ? 8 : 5;
  c.distortion.assign(dist.begin<double>(), dist.end<double>());
  for (std::size_t i = terms; i < c.distortion.size(); ++i) {
    LOUPE_CHECK(c.distortion[i] == 0.0, "OpenCV estimated a distortion term outside the model");
  }
  c.distortion.resize(terms, 0.0);
  std_intrinsics.convertTo(std_intrinsics, CV_64F);
  c.std_deviations.opencv.assign(std_intrinsics.begin<double>(), std_intrinsics.end<double>());
  const auto sd = [&](std::size_t i) { return i < c.std_deviations.opencv.size() ? c.std_deviations.opencv[i] : 0.0; };
  c.std_deviations.fx = sd(0);
  c.std_deviations.fy = sd(1);
  c.std_deviations.cx = sd(2);
  c.std_deviations.cy = sd(3);
  if (options.fix_aspect && c.std_deviations.fx == 0.0) c.std_deviations.fx = options.aspect_ratio * c.std_deviations.fy;
  for (std::size_t i = 0; i < c.distortion.size(); ++i) c.std_deviations.distortion.push_back(sd(4 + i));
  per_view.convertTo(per_view, CV_64F);
  c.per_view_rms_px.assign(per_view.begin<double>(), per_view.end<double>());
  for (std::size_t i = 0; i < views.size(); ++i) {
    c.rvecs.emplace_back(rvecs[i].at<double>(0), rvecs[i].at<double>(1), rvecs[i].at<double>(2));
    c.tvecs.emplace_back(tvecs[i].at<double>(0), tvecs[i].at<double>(1), tvecs[i].at<double>(2));
  }
  // Residuals and, from them, the sample's error figures (the same definition as OpenCV's).
  double total_sq = 0;
  std::size_t total_points = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const std::vector<cv::Point2f> projected = c.project(views[i].object_points, i);
    std::vector<cv::Point2f> r(projected.size());
    double sq = 0;
    for (std::size_t k = 0; k < projected.size(); ++k) {
      r[k] = views[i].image_points[k] - projected[k];
      sq += static_cast<double>(r[k].x) * r[k].x + static_cast<double>(r[k].y) * r[k].y;
    }
    total_sq += sq;
    total_points += projected.size();
    c.residuals.push_back(std::move(r));
  }
  c.rms_px = std::sqrt(total_sq / static_cast<double>(total_points));
  return c;
}

cv::Mat views_coverage_mask(const std::vector<CalibrationView>& views, cv::Size image_size) {
  cv::Mat mask = cv::Mat::zeros(image_size, CV_8U);
  for (const CalibrationView& v : views) {
    std::vector<cv::Point> points, hull;
    for (const cv::Point2f& p : v.image_points) points.emplace_back(cvRound(p.x), cvRound(p.y));
    if (points.size() < 3) continue;
    cv::convexHull(points, hull);
    cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  }
  return mask;
}

namespace {

// Unit rays of the pixels through a model; `valid` is false where the distortion could not be
// inverted (the model folds over far outside the calibrated field).
void unproject(const IntrinsicsCalibration& c, const std::vector<cv::Point2f>& pixels, std::vector<cv::Vec3d>& rays,
               std::vector<bool>& valid) {
  std::vector<cv::Point2f> normalised;
  cv::undistortPoints(pixels, normalised, cv::Mat(c.camera_matrix), c.distortion, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-9));
  std::vector<cv::Point3f> points;
  for (const cv::Point2f& n : normalised) points.emplace_back(n.x, n.y, 1.0f);
  std::vector<cv::Point2f> back;
  const cv::Vec3d zero(0, 0, 0);
  cv::projectPoints(points, zero, zero, cv::Mat(c.camera_matrix), c.distortion, back);
  rays.resize(pixels.size());
  valid.resize(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const cv::Vec3d r(normalised[i].x, normalised[i].y, 1.0);
    rays[i] = r / cv::norm(r);
    valid[i] = std::isfinite(normalised[i].x) && std::isfinite(normalised[i].y) && cv::norm(back[i] - pixels[i]) <= 1e-3;
  }
}

}  // namespace

ModelDifference model_difference(const IntrinsicsCalibration& a, const IntrinsicsCalibration& b,
                                 cv::Size image_size, int grid_step_px, const cv::Mat& covered) {
  if (grid_step_px < 1) throw Error("hold-out grid step must be >= 1 px");
  if (!covered.empty() && (covered.size() != image_size || covered.type() != CV_8U)) {
    throw Error("model difference: the coverage mask must be CV_8U of the image size");
  }
  std::vector<cv::Point2f> pixels;
  for (int v = 0; v < image_size.height; v += grid_step_px) {
    for (int u = 0; u < image_size.width; u += grid_step_px) pixels.emplace_back(static_cast<float>(u), static_cast<float>(v));
  }
  std::vector<bool> in_cover(pixels.size(), false);
  bool any_cover = false;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    in_cover[i] = !covered.empty() && covered.at<uchar>(cvRound(pixels[i].y), cvRound(pixels[i].x)) != 0;
    any_cover = any_cover || in_cover[i];
  }
  std::vector<cv::Vec3d> rays_a, rays_b;
  std::vector<bool> valid_a, valid_b;
  unproject(a, pixels, rays_a, valid_a);
  unproject(b, pixels, rays_b, valid_b);
  // The rotation b_from_a that best aligns the two models' rays of the same pixels (Kabsch, over
  // the covered part, or the whole image without a mask): a rotation of the camera frame is
  // absorbed by the extrinsics, so it is no disagreement of the intrinsics.
  cv::Matx33d H = cv::Matx33d::zeros();
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    if (valid_a[i] && valid_b[i] && (!any_cover || in_cover[i])) H += rays_a[i] * rays_b[i].t();
  }
  cv::Matx33d R = cv::Matx33d::eye();
  if (cv::norm(H) > 0) {
    cv::Mat w, u, vt;
    cv::SVD::compute(cv::Mat(H), w, u, vt);
    const cv::Matx33d U(u), Vt(vt);
    const double det = cv::determinant(Vt.t() * U.t());
    R = Vt.t() * cv::Matx33d(1, 0, 0, 0, 1, 0, 0, 0, det < 0 ? -1 : 1) * U.t();
  }
  ModelDifference d;
  d.rotation_deg = std::acos(std::clamp((cv::trace(R) - 1) / 2, -1.0, 1.0)) * 180.0 / CV_PI;
  double sum_sq = 0, covered_sq = 0;
  const auto one_way = [&](const std::vector<cv::Vec3d>& rays, const std::vector<bool>& valid, const cv::Matx33d& rot,
                           const IntrinsicsCalibration& to) {
    std::vector<cv::Point3d> turned;
    for (const cv::Vec3d& r : rays) {
      const cv::Vec3d t = rot * r;
      turned.emplace_back(t[0], t[1], t[2]);
    }
    std::vector<cv::Point2d> across;
    const cv::Vec3d zero(0, 0, 0);
    cv::projectPoints(turned, zero, zero, cv::Mat(to.camera_matrix), to.distortion, across);
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      if (!valid[i] || !std::isfinite(across[i].x) || !std::isfinite(across[i].y)) {
        ++d.not_inverted;
        continue;
      }
      const double e = cv::norm(across[i] - cv::Point2d(pixels[i]));
      d.max_px = std::max(d.max_px, e);
      sum_sq += e * e;
      ++d.samples;
      if (in_cover[i]) {
        d.covered_max_px = std::max(d.covered_max_px, e);
        covered_sq += e * e;
        ++d.covered_samples;
      }
    }
  };
  one_way(rays_a, valid_a, R, b);
  one_way(rays_b, valid_b, R.t(), a);
  d.rms_px = d.samples > 0 ? std::sqrt(sum_sq / d.samples) : 0.0;
  d.covered_rms_px = d.covered_samples > 0 ? std::sqrt(covered_sq / d.covered_samples) : 0.0;
  return d;
}

HoldOutCheck hold_out_check(const std::vector<CalibrationView>& views, cv::Size image_size,
                            const IntrinsicsCalibrationOptions& options, const HoldOutOptions& hold_out) {
  if (views.size() < 4) {
    throw Error("hold-out check needs at least 4 views (2 per half), got " + std::to_string(views.size()));
  }
  HoldOutCheck h;
  std::vector<CalibrationView> half_a, half_b;
  for (std::size_t i = 0; i < views.size(); ++i) {
    (i % 2 == 0 ? h.views_a : h.views_b).push_back(i);
    (i % 2 == 0 ? half_a : half_b).push_back(views[i]);
  }
  try {
    h.a = calibrate_intrinsics(half_a, image_size, options);
    h.b = calibrate_intrinsics(half_b, image_size, options);
  } catch (const Error& e) {
    throw Error(std::string("hold-out check: ") + e.what());
  }
  const ModelDifference d =
      model_difference(h.a, h.b, image_size, hold_out.grid_step_px, views_coverage_mask(views, image_size));
  h.max_px = d.max_px;
  h.rms_px = d.rms_px;
  h.samples = d.samples;
  h.not_inverted = d.not_inverted;
  h.covered_max_px = d.covered_max_px;
  h.covered_rms_px = d.covered_rms_px;
  h.covered_samples = d.covered_samples;
  h.rotation_deg = d.rotation_deg;
  return h;
}

}  // namespace loupe::calib
