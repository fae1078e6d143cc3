// Where a defocused silhouette's edge lies. A thin lens spreads each point of a part over its own
// circle of confusion, so the half-way crossing of a part's edge against the background stays on
// the silhouette whatever the blur. The layered blur of before (same_surface_levels -1, still the
// default) puts it up to about a sigma outwards, which biases every defocused line the procedures
// fit; with same_surface_levels = 3 it must stay where a thin lens puts it, without seams.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "hw/defocus_blur.h"

namespace loupe::hw {
namespace {

constexpr int kW = 480, kH = 400, kEdge = 240;  // the part covers columns [0, kEdge)
constexpr float kPart = 0.5f, kBackground = 0.06f;

struct SilhouetteCase {
  std::string name;
  std::function<float(int x, int y)> coc;  // signed CoC diameter (px) at a pixel
};

std::ostream& operator<<(std::ostream& os, const SilhouetteCase& c) { return os << c.name; }

// Per row, the column where the row crosses half-way between part and background.
double half_way_crossing(const cv::Mat& image, int row) {
  const float level = 0.5f * (kPart + kBackground);
  const float* p = image.ptr<float>(row);
  for (int x = kEdge - 60; x < kEdge + 60; ++x) {
    if (p[x] >= level && p[x + 1] < level) return x + (p[x] - level) / (p[x] - p[x + 1]);
  }
  return std::nan("");
}

// Where a thin lens puts that crossing in row y: each part column spreads over its own Gaussian
// (exact for a CoC that varies along the row; one that varies along the edge moves it less than
// 0.01 sigma here). A CoC that grows into the part moves it off the silhouette by up to 0.07 sigma.
double scattered_crossing(const std::function<float(int, int)>& coc, int y, double in_focus_sigma_px) {
  const auto covered = [&](double x) {
    double sum = 0.0;
    for (int c = 0; c < kEdge; ++c) {
      const double s = defocus_sigma_px(coc(c, y), in_focus_sigma_px);
      sum += 0.5 * (std::erf((c + 0.5 - x) / (s * std::sqrt(2.0))) - std::erf((c - 0.5 - x) / (s * std::sqrt(2.0))));
    }
    return sum;
  };
  double lo = kEdge - 40.0, hi = kEdge + 40.0;
  for (int i = 0; i < 40; ++i) (covered(0.5 * (lo + hi)) > 0.5 ? lo : hi) = 0.5 * (lo + hi);
  return 0.5 * (lo + hi);
}

class DefocusSilhouette : public testing::TestWithParam<SilhouetteCase> {};

TEST_P(DefocusSilhouette, HalfWayCrossingStaysOnTheSilhouette) {
  const SilhouetteCase& c = GetParam();
  cv::Mat radiance(kH, kW, CV_32FC1, cv::Scalar(0.0f)), coc(kH, kW, CV_32FC1, cv::Scalar(0.0f));
  cv::Mat mask(kH, kW, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kEdge; ++x) {
      radiance.at<float>(y, x) = kPart;
      coc.at<float>(y, x) = c.coc(x, y);
      mask.at<std::uint8_t>(y, x) = 255;
    }
  DefocusBlurOptions options;
  options.in_focus_sigma_px = 0.7;
  options.same_surface_levels = 3;
  const cv::Mat out = defocus_blur(radiance, coc, mask, kBackground, options);
  double worst = 0.0, lo = 1e9, hi = -1e9;
  int worst_row = -1;
  double truth = 0.0;
  for (int y = 100; y < 300; ++y) {
    const double sigma = defocus_sigma_px(c.coc(kEdge - 1, y), options.in_focus_sigma_px);
    const double x = half_way_crossing(out, y);
    ASSERT_FALSE(std::isnan(x)) << "row " << y << " has no crossing";
    if (y % 10 == 0) truth = scattered_crossing(c.coc, y, options.in_focus_sigma_px);  // it varies slowly
    const double off = (x - truth) / sigma;
    if (std::abs(off) > std::abs(worst)) worst = off, worst_row = y;
    lo = std::min(lo, x), hi = std::max(hi, x);
  }
  EXPECT_LT(std::abs(worst), 0.1) << "row " << worst_row << " is " << worst << " sigma off where a thin lens puts it";
  // A CoC that changes along the edge leaves it straight.
  EXPECT_LT(hi - lo, 0.1 * defocus_sigma_px(c.coc(kEdge - 1, 200), options.in_focus_sigma_px) + 0.05)
      << "the crossing ripples between columns " << lo << " and " << hi;
}

SilhouetteCase constant(float coc) {
  return {"constant_" + std::to_string(static_cast<int>(coc)), [coc](int, int) { return coc; }};
}
SilhouetteCase along_x(float from, float to) {
  return {"along_x_" + std::to_string(static_cast<int>(from)) + "_" + std::to_string(static_cast<int>(to)),
          [from, to](int x, int) { return from + (to - from) * x / (kEdge - 1.0f); }};
}
SilhouetteCase along_y(float from, float to) {
  return {"along_y_" + std::to_string(static_cast<int>(from)) + "_" + std::to_string(static_cast<int>(to)),
          [from, to](int, int y) { return from + (to - from) * y / (kH - 1.0f); }};
}

std::string case_name(const testing::TestParamInfo<SilhouetteCase>& info) {
  std::string n = info.param.name;
  std::replace(n.begin(), n.end(), '-', 'm');
  return n;
}

INSTANTIATE_TEST_SUITE_P(Cocs, DefocusSilhouette,
                         testing::Values(constant(20), constant(40), constant(45.6f), constant(60), constant(80),
                                         constant(-7), constant(-30), constant(-80), constant(28), along_x(20, 80), along_x(80, 20),
                                         along_x(-20, -80), along_x(-80, -20), along_y(20, 80), along_y(-20, -80)),
                         case_name);

// A surface whose depth crosses many levels (a cylinder's side seen from beside it) shows no seam:
// no background through it where one level hands over to the next (seen: 25 % at a CoC of -33 px).
TEST(DefocusSameSurface, NoBackgroundThroughASurfaceThatCrossesLevels) {
  for (const auto& [from, to] : {std::pair{-60.0f, 30.0f}, std::pair{-40.0f, -25.0f}, std::pair{20.0f, 90.0f}}) {
    cv::Mat radiance(kH, kW, CV_32FC1, cv::Scalar(0.03f)), coc(kH, kW, CV_32FC1);
    for (int x = 0; x < kW; ++x) coc.col(x).setTo(from + (to - from) * x / (kW - 1.0f));
    const cv::Mat mask(kH, kW, CV_8UC1, cv::Scalar(255));
    DefocusBlurOptions options;
    options.in_focus_sigma_px = 0.7;
    options.same_surface_levels = 3;
    const cv::Mat out = defocus_blur(radiance, coc, mask, 1.0f, options);
    // Within three of the widest sigmas (20 px) of the frame's sides the blur sees the border.
    double lo, hi;
    cv::minMaxLoc(out(cv::Rect(60, 0, kW - 120, kH)), &lo, &hi);
    EXPECT_NEAR(lo, 0.03, 0.003) << "CoC " << from << " to " << to;
    EXPECT_NEAR(hi, 0.03, 0.003) << "CoC " << from << " to " << to;
  }
}

// A widely blurred silhouette (sigma 42 px) runs smoothly across the part's mask: continuation no
// nearer level took is dropped in a ramp, not at the mask's edge (seen: a step of 8 grey levels).
TEST(DefocusSameSurface, AWidelyBlurredSilhouetteHasNoStepAtTheMask) {
  for (float c : {170.0f, -170.0f, 120.0f}) {
    cv::Mat radiance(kH, kW, CV_32FC1, cv::Scalar(0.0f)), coc(kH, kW, CV_32FC1, cv::Scalar(0.0f));
    cv::Mat mask(kH, kW, CV_8UC1, cv::Scalar(0));
    radiance.colRange(0, kEdge).setTo(0.567f), coc.colRange(0, kEdge).setTo(c), mask.colRange(0, kEdge).setTo(255);
    DefocusBlurOptions options;
    options.in_focus_sigma_px = 0.7;
    options.same_surface_levels = 3;
    const cv::Mat out = defocus_blur(radiance, coc, mask, 0.06f, options);
    const float* row = out.ptr<float>(kH / 2);
    // Away from the edge neighbouring columns differ by about the slope; at it, by no more.
    double slope = 0.0;
    for (int x = kEdge - 20; x < kEdge + 20; ++x) slope = std::max(slope, std::abs(double(row[x + 1] - row[x])));
    const double at_edge = std::abs(double(row[kEdge] - row[kEdge - 1]));
    const double nearby = std::abs(double(row[kEdge - 3] - row[kEdge - 4])) + std::abs(double(row[kEdge + 4] - row[kEdge + 3]));
    EXPECT_LT(at_edge, 0.75 * nearby + 1e-4) << "CoC " << c << ": a step at the mask (slope " << slope << ")";
  }
}

}  // namespace
}  // namespace loupe::hw
