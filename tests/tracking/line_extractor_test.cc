// The line extractor (Canny + angle-windowed PPHT + gradient-weighted TLS refinement) on synthetic
// Gaussian edges with an exactly known sub-pixel position (tests/tracking/synthetic_edges.h):
// accuracy over many random angles and offsets against issue 5's targets (angle <= 0.005 deg,
// offset <= 0.05 px at sigma 1.2 px, noise 3 grey levels), expectations, ROI, failures, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.h"
#include "tracking/line_extractor.h"
#include "tracking/synthetic_edges.h"

namespace loupe::tracking {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
using loupe::testing::EdgeImageSpec;
using loupe::testing::make_edge_image;

// The line through `through` at angle phi (atan2(-A, B)).
Line2d line_at(double phi, const Eigen::Vector2d& through) {
  const Eigen::Vector2d d(std::cos(phi), std::sin(phi));
  return Line2d::through_points(through, through + d);
}

struct Errors {
  double angle_deg, offset_px;
};

// Angle error (mod pi) and the distance of the extracted segment's midpoint from the true line.
Errors errors_of(const ExtractedLine& found, const Line2d& truth) {
  const Eigen::Vector2d mid = 0.5 * (found.p1 + found.p2);
  return {angle_difference_mod_pi(found.line.angle(), truth.angle()) / kDeg,
          std::abs(truth.signed_distance(mid))};
}

struct Summary {
  double max_angle = 0, max_offset = 0, rms_angle_sum = 0, rms_offset_sum = 0;
  int n = 0;
  void add(const Errors& e) {
    max_angle = std::max(max_angle, e.angle_deg);
    max_offset = std::max(max_offset, e.offset_px);
    rms_angle_sum += e.angle_deg * e.angle_deg;
    rms_offset_sum += e.offset_px * e.offset_px;
    ++n;
  }
  double rms_angle() const { return std::sqrt(rms_angle_sum / n); }
  double rms_offset_px() const { return std::sqrt(rms_offset_sum / n); }
  void print(const char* what) const {
    std::printf("[ figures  ] %s: %d edges, angle error max %.5f deg rms %.5f deg, offset max %.4f px rms %.4f px\n",
                what, n, max_angle, rms_angle(), max_offset, rms_offset_px());
  }
};

struct TrialFigures {
  Summary refined, centroid_only, hough_only;
  double crb_angle_rms = 0, crb_offset_rms = 0;
};

// Random edges through the middle third of a 320 x 240 image (edge lengths 240..400 px) at random
// angles and sub-pixel offsets, an expected angle up to 3 deg off, dark..bright grey levels.
TrialFigures run_random_edges(int trials, double dark, double bright, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(0.0, std::numbers::pi), shift(-25.0, 25.0), guess(-3.0, 3.0);
  TrialFigures f;
  LineExtractorOptions unrefined, centroid;
  unrefined.refine = false;
  centroid.refinement.profile_fit = false;
  double crb_angle2 = 0.0, crb_offset2 = 0.0;
  for (int i = 0; i < trials; ++i) {
    EdgeImageSpec spec;
    spec.seed = seed + 100 + i;
    spec.dark = dark, spec.bright = bright;
    const double phi = angle(rng);
    const Line2d truth = line_at(phi, {160.0 + shift(rng), 120.0 + shift(rng)});
    const cv::Mat image = make_edge_image(truth, spec);
    LineSearch search;
    search.expected_angle_rad = phi + guess(rng) * kDeg;
    const LineExtraction r = extract_lines(image, search);
    EXPECT_TRUE(r.ok()) << "trial " << i << ": " << r.failure;
    if (!r.ok()) continue;
    EXPECT_EQ(r.lines.size(), 1u) << "trial " << i;
    const ExtractedLine& l = r.lines[0];
    EXPECT_NEAR(l.line.a * l.line.a + l.line.b * l.line.b, 1.0, 1e-12);
    EXPECT_GT(l.confidence, 0.8) << "trial " << i;
    EXPECT_LT(l.rms_residual_px, 0.5) << "trial " << i;
    EXPECT_GT((l.p2 - l.p1).norm(), 200.0) << "trial " << i;  // spans the edge across the image
    EXPECT_NEAR(l.line.signed_distance(l.p1), 0.0, 1e-9);
    f.refined.add(errors_of(l, truth));
    // Cramer-Rao bound of this edge's angle and offset, the grey levels known: per unit length
    // the offset information is C^2 / (2 sqrt(pi) s sigma_n^2) (s: the edge width with the
    // pixel's box, sigma_n: the noise with 8-bit rounding); the angle's is that times L^3 / 12.
    const double s_eff = std::sqrt(spec.sigma_px * spec.sigma_px + 1.0 / 12.0);
    const double noise2 = spec.noise_sigma * spec.noise_sigma + 1.0 / 12.0;
    const double contrast = spec.bright - spec.dark, length = (l.p2 - l.p1).norm();
    const double info = contrast * contrast / (2.0 * std::sqrt(std::numbers::pi) * s_eff * noise2);
    crb_angle2 += 12.0 / (info * length * length * length) / (kDeg * kDeg);
    crb_offset2 += 1.0 / (info * length);
    const LineExtraction h = extract_lines(image, search, unrefined);
    const LineExtraction c = extract_lines(image, search, centroid);
    EXPECT_TRUE(h.ok() && c.ok()) << h.failure << c.failure;
    if (h.ok()) f.hough_only.add(errors_of(h.lines[0], truth));
    if (c.ok()) f.centroid_only.add(errors_of(c.lines[0], truth));
  }
  f.crb_angle_rms = std::sqrt(crb_angle2 / trials);
  f.crb_offset_rms = std::sqrt(crb_offset2 / trials);
  return f;
}

// Issue 5's targets (sigma 1.2 px, noise 3 grey levels): angle <= 0.005 deg, offset <= 0.05 px.
// Asserted as RMS over random edges of contrast 100 grey levels, with the largest offset error
// within the target too. The largest angle error cannot be: the Cramer-Rao bound itself is about
// 0.0025 deg RMS here, so 40 edges give a largest error near 2.5 x that; it is held to twice the
// target, and the estimator to within 1.6 x the bound (it is about 1.4 x: the band is finite and
// its grey levels are estimated).
TEST(LineExtractor, MeetsTheAccuracyTargetsOnRandomGaussianEdges) {
  const TrialFigures f = run_random_edges(40, 60.0, 160.0, 20261214);
  f.refined.print("contrast 100, refined (target: angle <= 0.005 deg, offset <= 0.05 px)");
  std::printf("[ figures  ] contrast 100, Cramer-Rao bound: angle rms %.5f deg, offset rms %.4f px\n",
              f.crb_angle_rms, f.crb_offset_rms);
  f.centroid_only.print("contrast 100, gradient-centroid TLS alone (no profile fit)");
  f.hough_only.print("contrast 100, Hough segment alone");
  EXPECT_LE(f.refined.rms_angle(), 0.005);
  EXPECT_LE(f.refined.rms_offset_px(), 0.05);
  EXPECT_LE(f.refined.max_offset, 0.05);
  EXPECT_LE(f.refined.max_angle, 2 * 0.005);
  EXPECT_LE(f.refined.rms_angle(), 1.6 * f.crb_angle_rms);
  // Each stage earns its place.
  EXPECT_LT(f.refined.rms_angle(), f.centroid_only.rms_angle());
  EXPECT_LT(10.0 * f.centroid_only.rms_offset_px(), f.hough_only.rms_offset_px());
}

TEST(LineExtractor, MeetsTheAngleTargetOnEveryHighContrastEdge) {
  // A backlit part: contrast 200 grey levels (halving every noise-limited error).
  const TrialFigures f = run_random_edges(20, 25.0, 225.0, 7);
  f.refined.print("contrast 200, refined");
  std::printf("[ figures  ] contrast 200, Cramer-Rao bound: angle rms %.5f deg, offset rms %.4f px\n",
              f.crb_angle_rms, f.crb_offset_rms);
  EXPECT_LE(f.refined.max_angle, 0.005);
  EXPECT_LE(f.refined.max_offset, 0.05);
}

TEST(LineExtractor, FindsTheLineWithoutAnExpectedAngle) {
  Summary s;
  for (int i = 0; i < 6; ++i) {
    EdgeImageSpec spec;
    spec.seed = 7 + i;
    const double phi = (17.0 + 29.3 * i) * kDeg;
    const Line2d truth = line_at(phi, {161.3, 118.7});
    const LineExtraction r = extract_lines(make_edge_image(truth, spec), {});
    ASSERT_TRUE(r.ok()) << r.failure;
    s.add(errors_of(r.lines[0], truth));
    const double a = r.lines[0].line.angle();
    EXPECT_TRUE(a > -std::numbers::pi / 2 && a <= std::numbers::pi / 2) << a;
  }
  s.print("full angle search");
  EXPECT_LE(s.max_angle, 0.005);
  EXPECT_LE(s.max_offset, 0.05);
}

TEST(LineExtractor, AxisAlignedEdgesHaveNoSubPixelPhaseBias) {
  // Along an axis-aligned edge the sub-pixel phase is the same at every station, so no averaging
  // over phases hides a phase-dependent bias. Without noise the error is the bias, the estimator's
  // and that of the 8-bit rounding, which is then the same along the whole edge (up to 0.5 grey
  // level over a peak gradient of 33 levels/px: 0.015 px); noise dithers the rounding, and with
  // noise 3 the targets hold.
  for (const double noise : {0.0, 3.0}) {
    Summary s;
    for (int i = 0; i < 5; ++i) {
      const double offset = 0.1 + 0.2 * i;
      for (const double phi : {0.0, 90.0 * kDeg}) {
        const Line2d truth = line_at(phi, {150.0 + offset, 110.0 + offset});
        EdgeImageSpec spec;
        spec.seed = 50 + i;
        spec.noise_sigma = noise;
        LineSearch search;
        search.expected_angle_rad = phi;
        const LineExtraction r = extract_lines(make_edge_image(truth, spec), search);
        ASSERT_TRUE(r.ok()) << r.failure;
        s.add(errors_of(r.lines[0], truth));
      }
    }
    if (noise == 0.0) {
      s.print("axis-aligned, offsets 0.1..0.9 px, no noise");
      EXPECT_LE(s.max_offset, 0.02);
      EXPECT_LE(s.max_angle, 0.001);
    } else {
      s.print("axis-aligned, offsets 0.1..0.9 px, noise 3");
      EXPECT_LE(s.max_offset, 0.05);
      EXPECT_LE(s.rms_angle(), 0.005);
    }
  }
}

// A bright bar between two parallel edges 30 px apart, and a crossing edge far off in angle.
cv::Mat bar_image(Line2d* left, Line2d* right) {
  const double phi = 80.0 * kDeg;
  *left = line_at(phi, {140.0, 120.0});
  *right = line_at(phi, {170.4, 120.0});
  std::vector<Eigen::Vector2d> quad;
  const Eigen::Vector2d d(std::cos(phi), std::sin(phi));
  const Eigen::Vector2d a(140.0, 120.0), b(170.4, 120.0);
  quad = {a - 200 * d, b - 200 * d, b + 200 * d, a + 200 * d};
  return loupe::testing::make_polygon_image(quad, {});
}

TEST(LineExtractor, PrefersTheEdgeNearestTheExpectedLineAndTakesItsOrientation) {
  Line2d left, right;
  const cv::Mat image = bar_image(&left, &right);
  for (const Line2d* want : {&left, &right}) {
    LineSearch search;
    Line2d expected = *want;
    expected.c += 3.0;  // predicted 3 px off
    search.expected_line = expected.flipped();
    const LineExtraction r = extract_lines(image, search);
    ASSERT_TRUE(r.ok()) << r.failure;
    ASSERT_EQ(r.lines.size(), 2u);
    EXPECT_LT(errors_of(r.lines[0], *want).offset_px, 0.05);
    EXPECT_GT(r.lines[0].line.normal().dot(search.expected_line->normal()), 0.0);
    // max_offset_px drops the other edge (30 px away).
    search.max_offset_px = 10.0;
    const LineExtraction near = extract_lines(image, search);
    ASSERT_EQ(near.lines.size(), 1u);
    EXPECT_LT(errors_of(near.lines[0], *want).offset_px, 0.05);
  }
  // Unexpected: both edges, the stronger first; max_lines caps the list.
  LineSearch search;
  search.expected_angle_rad = 80.0 * kDeg;
  EXPECT_EQ(extract_lines(image, search).lines.size(), 2u);
  search.max_lines = 1;
  EXPECT_EQ(extract_lines(image, search).lines.size(), 1u);
}

TEST(LineExtractor, SearchesOnlyTheRegionOfInterestInImageCoordinates) {
  Line2d left, right;
  const cv::Mat image = bar_image(&left, &right);
  LineSearch search;
  search.roi = cv::Rect(150, 60, 60, 120);  // holds the right edge only
  const LineExtraction r = extract_lines(image, search);
  ASSERT_TRUE(r.ok()) << r.failure;
  ASSERT_EQ(r.lines.size(), 1u);
  EXPECT_LT(errors_of(r.lines[0], right).offset_px, 0.05);
  for (const auto& p : {r.lines[0].p1, r.lines[0].p2}) {
    EXPECT_GE(p.y(), 59.0);
    EXPECT_LE(p.y(), 181.0);
  }
  // A roi reaching past the image is clipped.
  search.roi = cv::Rect(150, -50, 500, 500);
  const LineExtraction clipped = extract_lines(image, search);
  ASSERT_TRUE(clipped.ok()) << clipped.failure;
  EXPECT_LT(errors_of(clipped.lines[0], right).offset_px, 0.05);
}

// The caller's frame is measured, never changed: a search blurred its region of the frame in place
// (since the first version), so that a second search of the same region found other lines.
TEST(LineExtractor, LeavesTheFrameAsItWasAndFindsTheSameLinesTwice) {
  Line2d left, right;
  const cv::Mat image = bar_image(&left, &right);
  const cv::Mat before = image.clone();
  LineSearch search;
  search.roi = cv::Rect(150, 60, 60, 120);
  const LineExtraction first = extract_lines(image, search);
  EXPECT_EQ(cv::norm(image, before, cv::NORM_INF), 0.0) << "the search changed the frame";
  const LineExtraction second = extract_lines(image, search);
  ASSERT_TRUE(first.ok()) << first.failure;
  ASSERT_EQ(first.lines.size(), second.lines.size());
  for (std::size_t i = 0; i < first.lines.size(); ++i) {
    EXPECT_EQ(first.lines[i].p1, second.lines[i].p1);
    EXPECT_EQ(first.lines[i].p2, second.lines[i].p2);
    EXPECT_EQ(first.lines[i].line.c, second.lines[i].line.c);
  }
}

TEST(LineExtractor, TheAngleWindowExcludesEdgesOutsideIt) {
  const Line2d truth = line_at(30.0 * kDeg, {160.0, 120.0});
  const cv::Mat image = make_edge_image(truth);
  LineSearch search;
  search.expected_angle_rad = 50.0 * kDeg;
  search.angle_tolerance_rad = 10.0 * kDeg;
  const LineExtraction r = extract_lines(image, search);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.failure.find("no line"), std::string::npos) << r.failure;
  EXPECT_NE(r.failure.find("within 10.00 deg of 50.00 deg"), std::string::npos) << r.failure;
  // Angles are modulo pi: 210 deg is the same line as 30 deg.
  search.expected_angle_rad = 210.0 * kDeg;
  const LineExtraction same = extract_lines(image, search);
  ASSERT_TRUE(same.ok()) << same.failure;
  EXPECT_LT(errors_of(same.lines[0], truth).angle_deg, 0.005);
  EXPECT_GT(std::cos(same.lines[0].line.angle() - 210.0 * kDeg), 0.0);
}

TEST(LineExtractor, FailsWithAReason) {
  const cv::Mat flat(240, 320, CV_8U, cv::Scalar(90));
  const LineExtraction none = extract_lines(flat, {});
  EXPECT_FALSE(none.ok());
  EXPECT_NE(none.failure.find("no edges in roi (0, 0, 320, 240)"), std::string::npos) << none.failure;

  const Line2d truth = line_at(10.0 * kDeg, {160.0, 120.0});
  LineSearch search;
  search.expected_line = line_at(10.0 * kDeg, {160.0, 200.0});
  search.max_offset_px = 20.0;
  const LineExtraction far = extract_lines(make_edge_image(truth), search);
  EXPECT_FALSE(far.ok());
  EXPECT_NE(far.failure.find("none within 20.0 px of the expected line"), std::string::npos) << far.failure;

  search = {};
  search.roi = cv::Rect(0, 0, 10, 10);
  const LineExtraction tiny = extract_lines(make_edge_image(truth), search);
  EXPECT_FALSE(tiny.ok());
  EXPECT_NE(tiny.failure.find("too small"), std::string::npos) << tiny.failure;
}

TEST(LineExtractor, AcceptsColourImages) {
  const Line2d truth = line_at(-35.0 * kDeg, {160.0, 120.0});
  cv::Mat bgr;
  cv::cvtColor(make_edge_image(truth), bgr, cv::COLOR_GRAY2BGR);
  const LineExtraction r = extract_lines(bgr, {});
  ASSERT_TRUE(r.ok()) << r.failure;
  EXPECT_LT(errors_of(r.lines[0], truth).offset_px, 0.05);
}

TEST(LineExtractor, RejectsBadInput) {
  const cv::Mat image = make_edge_image(line_at(0.3, {160.0, 120.0}));
  EXPECT_THROW(extract_lines(cv::Mat(), {}), Error);
  EXPECT_THROW(extract_lines(cv::Mat(10, 10, CV_16U, cv::Scalar(0)), {}), Error);
  LineSearch outside;
  outside.roi = cv::Rect(400, 300, 50, 50);
  try {
    extract_lines(image, outside);
    ADD_FAILURE() << "no error for a roi outside the image";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("roi (400, 300, 50, 50) lies outside the 320 x 240 image"),
              std::string::npos)
        << e.what();
  }
  LineSearch tolerance;
  tolerance.expected_angle_rad = 0.3;
  tolerance.angle_tolerance_rad = 0.0;
  EXPECT_THROW(extract_lines(image, tolerance), Error);
  LineSearch lines;
  lines.max_lines = 0;
  EXPECT_THROW(extract_lines(image, lines), Error);
  LineExtractorOptions bad;
  bad.canny_high = 1.0;
  bad.canny_low = 10.0;
  EXPECT_THROW(extract_lines(image, {}, bad), Error);
  bad = {};
  bad.refinement.iterations = 0;
  EXPECT_THROW(extract_lines(image, {}, bad), Error);
}

TEST(SyntheticEdges, PixelValuesAreTheExactMeanOfTheEdgeProfile) {
  // Against brute-force integration on a fine sub-grid.
  const Line2d l = line_at(0.37, {10.2, 7.9});
  for (const auto& [u, v] : {std::pair{10.0, 8.0}, {11.0, 7.0}, {9.0, 9.0}, {12.0, 8.0}}) {
    double mean = 0.0;
    const int n = 200;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const double x = u - 0.5 + (i + 0.5) / n, y = v - 0.5 + (j + 0.5) / n;
        mean += loupe::testing::std_normal_cdf(l.signed_distance({x, y}) / 1.2);
      }
    }
    mean /= n * n;
    EXPECT_NEAR(loupe::testing::edge_fraction(l, 1.2, u, v), mean, 1e-6);
  }
  // Axis-aligned: the 1D form.
  const Line2d vertical = line_at(std::numbers::pi / 2, {5.3, 0.0});
  EXPECT_NEAR(loupe::testing::edge_fraction(vertical, 1.2, 5.0, 3.0), 0.5 + 0.0, 0.2);
  EXPECT_NEAR(loupe::testing::edge_fraction(vertical, 1.2, 5.3, 3.0) +
                  loupe::testing::edge_fraction(vertical.flipped(), 1.2, 5.3, 3.0),
              1.0, 1e-12);
}

}  // namespace
}  // namespace loupe::tracking
