// The Calibrate light (OpenCV interactive-calibration's rule) and the options advice, on
// calibrations from synthetic views: a 9 x 6 board of 10 mm squares projected through a known
// camera (1280 x 960, f = 1500 px, mild radial distortion) with 0.1 px of noise.
#include "calib/intrinsics_quality.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "core/error.h"

namespace loupe::calib {
namespace {

constexpr double kDeg = CV_PI / 180;
const cv::Size kImage{1280, 960};
const cv::Size kPattern{9, 6};

struct ViewPose {
  double x_mm, y_mm, z_mm, tilt_deg, axis_deg;
};

std::vector<CalibrationView> make_views(const std::vector<ViewPose>& poses, double noise_px, uint64_t seed = 7) {
  const cv::Matx33d K(1500, 0, 640, 0, 1500, 480, 0, 0, 1);
  const std::vector<double> dist{-0.08, 0.05, 0, 0, 0};
  std::vector<cv::Point3f> board;
  for (int j = 0; j < kPattern.height; ++j) {
    for (int i = 0; i < kPattern.width; ++i) board.emplace_back(10.f * i, 10.f * j, 0.f);
  }
  const cv::Vec3d centre(40, 25, 0);
  cv::RNG rng(seed);
  std::vector<CalibrationView> views;
  for (std::size_t n = 0; n < poses.size(); ++n) {
    const ViewPose& p = poses[n];
    const double a = p.axis_deg * kDeg;
    const cv::Vec3d rvec = cv::Vec3d(std::cos(a), std::sin(a), 0) * (p.tilt_deg * kDeg);
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    const cv::Vec3d tvec = cv::Vec3d(p.x_mm, p.y_mm, p.z_mm) - R * centre;
    std::vector<cv::Point2f> uv;
    cv::projectPoints(board, rvec, tvec, K, dist, uv);
    for (cv::Point2f& q : uv) {
      q.x += static_cast<float>(rng.gaussian(noise_px));
      q.y += static_cast<float>(rng.gaussian(noise_px));
    }
    views.push_back({"view" + std::to_string(n), board, uv});
  }
  return views;
}

CoverageBars bars_of(const std::vector<CalibrationView>& views) {
  std::vector<BoardViewParams> params;
  for (const CalibrationView& v : views) params.push_back(board_view_params(v.image_points, kPattern, kImage));
  return coverage_bars(params);
}

// Twelve views over the image, tilted 30 degrees about axes all round, at 300 to 400 mm.
std::vector<ViewPose> spread_poses() {
  std::vector<ViewPose> poses;
  for (int n = 0; n < 12; ++n) {
    const double a = 2 * CV_PI * n / 12;
    poses.push_back({60 * std::cos(a), 45 * std::sin(a), 300.0 + 100 * (n % 3) / 2, 30, 30.0 * n});
  }
  return poses;
}

// Twelve views over the image, within 2 degrees of square-on.
std::vector<ViewPose> square_on_poses() {
  std::vector<ViewPose> poses;
  for (int n = 0; n < 12; ++n) {
    const double a = 2 * CV_PI * n / 12;
    poses.push_back({60 * std::cos(a), 45 * std::sin(a), 320.0 + 10 * (n % 3), 1.0 + (n % 2), 30.0 * n});
  }
  return poses;
}

const IntrinsicsAdvice* find(const std::vector<IntrinsicsAdvice>& advice, const std::string& prefix) {
  for (const IntrinsicsAdvice& a : advice) {
    if (a.change.rfind(prefix, 0) == 0) return &a;
  }
  return nullptr;
}

TEST(IntrinsicsQuality, AWellSpreadSetIsReady) {
  const auto views = make_views(spread_poses(), 0.1);
  const IntrinsicsCalibration c = calibrate_intrinsics(views, kImage);
  const IntrinsicsQuality q = intrinsics_quality(c);
  EXPECT_TRUE(q.ready) << q.reason;
  ASSERT_EQ(q.criteria.size(), 6u);
  const char* names[] = {"views", "rms", "fx", "fy", "cx", "cy"};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(q.criteria[i].name, names[i]);
    EXPECT_TRUE(q.criteria[i].pass) << q.criteria[i].describe();
  }
  EXPECT_EQ(q.criteria[0].value, 12);
  EXPECT_NEAR(q.criteria[1].value, 0.1 * std::sqrt(2.0), 0.02);  // the noise, over u and v
  EXPECT_NEAR(q.criteria[2].value, 1.96 * c.std_deviations.fx / c.camera_matrix(0, 0), 1e-15);
  EXPECT_LT(q.criteria[2].value, 0.01);
  EXPECT_NEAR(c.camera_matrix(0, 0), 1500, 5);
  EXPECT_EQ(q.reason.rfind("ready: 12 views, RMS 0.1", 0), 0u) << q.reason;  // 0.14
  EXPECT_EQ(q.criteria[3].describe().rfind("fy: 1.96 sigma = 0.", 0), 0u) << q.criteria[3].describe();

  // Tilted all round: no aspect-ratio advice; the true camera has no k3 and no tangential terms.
  const CoverageBars bars = bars_of(views);
  EXPECT_GE(bars.skew.progress, 0.5);
  const auto advice = advise_intrinsics_options(bars, c);
  EXPECT_EQ(find(advice, "fix_aspect"), nullptr);
  EXPECT_EQ(find(advice, "fix_principal_point"), nullptr);
  const IntrinsicsAdvice* k3 = find(advice, "radial_terms = 2");
  ASSERT_NE(k3, nullptr);
  EXPECT_EQ(k3->options.radial_terms, 2);
  EXPECT_FALSE(k3->options.zero_tangent);  // one change each
  EXPECT_NE(k3->reason.find("k3 = "), std::string::npos) << k3->reason;
  EXPECT_GT(1.96 * c.std_deviations.distortion[4], std::abs(c.distortion[4]));
}

TEST(IntrinsicsQuality, FiveViewsFailOnViews) {
  auto poses = spread_poses();
  poses.resize(5);
  const IntrinsicsCalibration c = calibrate_intrinsics(make_views(poses, 0.1), kImage);
  const IntrinsicsQuality q = intrinsics_quality(c);
  EXPECT_FALSE(q.ready);
  EXPECT_FALSE(q.criteria[0].pass);
  EXPECT_EQ(q.criteria[0].value, 5);
  EXPECT_EQ(q.reason, "views: 5 of 10: capture 5 more");
  EXPECT_EQ(q.criteria[0].describe(), "views: 5 (at least 10): FAIL");
}

TEST(IntrinsicsQuality, NoisyPointsFailOnRms) {
  const IntrinsicsCalibration c = calibrate_intrinsics(make_views(spread_poses(), 1.0), kImage);
  const IntrinsicsQuality q = intrinsics_quality(c);
  EXPECT_FALSE(q.ready);
  EXPECT_TRUE(q.criteria[0].pass);
  EXPECT_FALSE(q.criteria[1].pass);
  EXPECT_NEAR(q.criteria[1].value, std::sqrt(2.0), 0.1);
  EXPECT_EQ(q.reason.rfind("rms: 1.3", 0) == 0 || q.reason.rfind("rms: 1.4", 0) == 0, true) << q.reason;
  EXPECT_NE(q.reason.find("(below 0.5 px): FAIL: check the detections"), std::string::npos) << q.reason;
}

TEST(IntrinsicsQuality, SquareOnViewsGetTheAspectRatioAdvice) {
  const auto views = make_views(square_on_poses(), 0.1);
  const CoverageBars bars = bars_of(views);
  EXPECT_LT(bars.skew.progress, 0.2);
  const IntrinsicsCalibration c = calibrate_intrinsics(views, kImage);
  const auto advice = advise_intrinsics_options(bars, c);
  const IntrinsicsAdvice* aspect = find(advice, "fix_aspect");
  ASSERT_NE(aspect, nullptr);
  // The distortion terms come first when undetermined; the aspect-ratio advice is there either way.
  EXPECT_NE(std::find_if(advice.begin(), advice.end(), [](const IntrinsicsAdvice& a) { return a.change.rfind("fix_aspect", 0) == 0; }), advice.end());
  EXPECT_TRUE(aspect->options.fix_aspect);
  EXPECT_EQ(aspect->options.aspect_ratio, 1.0);
  EXPECT_EQ(aspect->options.radial_terms, 3);
  EXPECT_NE(aspect->reason.find("the Skew bar is at"), std::string::npos) << aspect->reason;
  // Square-on views pin the focal lengths down far less than tilted ones do.
  const IntrinsicsQuality q = intrinsics_quality(c);
  const IntrinsicsQuality spread = intrinsics_quality(calibrate_intrinsics(make_views(spread_poses(), 0.1), kImage));
  EXPECT_GT(q.criteria[2].value, 5 * spread.criteria[2].value);
  // Once the aspect ratio is fixed, that advice is not given again.
  IntrinsicsCalibrationOptions fixed;
  fixed.fix_aspect = true;
  const auto again = advise_intrinsics_options(bars, calibrate_intrinsics(views, kImage, fixed));
  EXPECT_EQ(find(again, "fix_aspect"), nullptr);
}

TEST(IntrinsicsQuality, BadOptionsAreErrors) {
  IntrinsicsQualityOptions o;
  o.min_views = 0;
  const IntrinsicsCalibration c = calibrate_intrinsics(make_views(spread_poses(), 0.1), kImage);
  try {
    intrinsics_quality(c, o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "intrinsics quality: min_views must be >= 1, got 0");
  }
}

}  // namespace
}  // namespace loupe::calib
