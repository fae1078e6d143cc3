// Feature extraction on 2448 x 2050 frames (paper 000's cameras): the line extractor full frame
// and in a predicted 300 x 200 ROI (issue 5's target: <= 3 ms in the ROI), its stages (Canny,
// OpenCV's HoughLinesP at 1 deg for scale, the refinement), and the other extractors.
// Synthetic frames: one Gaussian edge (sigma 1.2 px, noise 3) across the frame, or a polygon.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "tracking/circle_edge.h"
#include "tracking/corner_features.h"
#include "tracking/line_extractor.h"
#include "tracking/marker_detection.h"
#include "tracking/otsu_region.h"

namespace {

using namespace loupe;
using namespace loupe::tracking;
constexpr double kDeg = std::numbers::pi / 180.0;
const cv::Size kFrame(2448, 2050);

double phi_cdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

// A frame holding one edge at 31 deg through the centre (point-sampled Gaussian edge + noise).
const cv::Mat& edge_frame() {
  static const cv::Mat frame = [] {
    const Eigen::Vector2d c(1224.3, 1025.6);
    const Line2d l = Line2d::through_points(c, c + Eigen::Vector2d(std::cos(31 * kDeg), std::sin(31 * kDeg)));
    cv::Mat f(kFrame, CV_8U);
    std::mt19937 rng(1);
    std::normal_distribution<double> noise(0.0, 3.0);
    for (int y = 0; y < f.rows; ++y) {
      for (int x = 0; x < f.cols; ++x) {
        const double v = 60.0 + 100.0 * phi_cdf(l.signed_distance({x, y}) / 1.2) + noise(rng);
        f.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(v);
      }
    }
    return f;
  }();
  return frame;
}

// The ROI a model prediction would give: 300 x 200 around the edge's middle.
const cv::Rect kRoi(1224 - 150, 1025 - 100, 300, 200);

void BM_Lines_FullFrame_AnyAngle(benchmark::State& state) {
  const cv::Mat& f = edge_frame();
  for (auto _ : state) benchmark::DoNotOptimize(extract_lines(f, {}));
}
BENCHMARK(BM_Lines_FullFrame_AnyAngle)->Unit(benchmark::kMillisecond);

void BM_Lines_FullFrame_ExpectedAngle(benchmark::State& state) {
  const cv::Mat& f = edge_frame();
  LineSearch s;
  s.expected_angle_rad = 30.0 * kDeg;
  for (auto _ : state) benchmark::DoNotOptimize(extract_lines(f, s));
}
BENCHMARK(BM_Lines_FullFrame_ExpectedAngle)->Unit(benchmark::kMillisecond);

void BM_Lines_Roi300x200_ExpectedAngle(benchmark::State& state) {
  const cv::Mat& f = edge_frame();
  LineSearch s;
  s.roi = kRoi;
  s.expected_angle_rad = 30.0 * kDeg;
  for (auto _ : state) benchmark::DoNotOptimize(extract_lines(f, s));
}
BENCHMARK(BM_Lines_Roi300x200_ExpectedAngle)->Unit(benchmark::kMillisecond);

void BM_Lines_Roi300x200_HoughOnly(benchmark::State& state) {
  const cv::Mat& f = edge_frame();
  LineSearch s;
  s.roi = kRoi;
  s.expected_angle_rad = 30.0 * kDeg;
  LineExtractorOptions o;
  o.refine = false;
  for (auto _ : state) benchmark::DoNotOptimize(extract_lines(f, s, o));
}
BENCHMARK(BM_Lines_Roi300x200_HoughOnly)->Unit(benchmark::kMillisecond);

void BM_Lines_Roi300x200_CentroidRefinementOnly(benchmark::State& state) {
  const cv::Mat& f = edge_frame();
  LineSearch s;
  s.roi = kRoi;
  s.expected_angle_rad = 30.0 * kDeg;
  LineExtractorOptions o;
  o.refinement.profile_fit = false;
  for (auto _ : state) benchmark::DoNotOptimize(extract_lines(f, s, o));
}
BENCHMARK(BM_Lines_Roi300x200_CentroidRefinementOnly)->Unit(benchmark::kMillisecond);

// For scale: OpenCV's stages on the full frame (issue 5 measured Canny 5 ms + HoughLinesP 9 ms).
void BM_OpenCV_Canny_FullFrame(benchmark::State& state) {
  const cv::Mat& f = edge_frame();
  cv::Mat edges;
  for (auto _ : state) {
    cv::Canny(f, edges, 20, 50, 3, true);
    benchmark::DoNotOptimize(edges.data);
  }
}
BENCHMARK(BM_OpenCV_Canny_FullFrame)->Unit(benchmark::kMillisecond);

void BM_OpenCV_HoughLinesP_1deg_FullFrame(benchmark::State& state) {
  cv::Mat edges;
  cv::Canny(edge_frame(), edges, 20, 50, 3, true);
  std::vector<cv::Vec4i> lines;
  for (auto _ : state) {
    cv::HoughLinesP(edges, lines, 1.0, 1.0 * kDeg, 25, 25, 4);
    benchmark::DoNotOptimize(lines.data());
  }
}
BENCHMARK(BM_OpenCV_HoughLinesP_1deg_FullFrame)->Unit(benchmark::kMillisecond);

void BM_EdgeRefinement_300px(benchmark::State& state) {
  const cv::Mat& f = edge_frame();
  const Eigen::Vector2d c(1224.3, 1025.6), d(std::cos(31 * kDeg), std::sin(31 * kDeg));
  const Line2d guess = Line2d::through_points(c + Eigen::Vector2d(0.5, -0.4), c + Eigen::Vector2d(0.5, -0.4) + d);
  const GradientField g = make_gradient_field(f, kRoi);
  for (auto _ : state) benchmark::DoNotOptimize(refine_edge_line(g, guess, c - 150 * d, c + 150 * d));
}
BENCHMARK(BM_EdgeRefinement_300px)->Unit(benchmark::kMillisecond);

// A bright quadrilateral (a block face) and a dark hole on a frame, for the other extractors.
const cv::Mat& shapes_frame() {
  static const cv::Mat frame = [] {
    cv::Mat f(kFrame, CV_8U, cv::Scalar(50));
    const std::vector<cv::Point> quad = {{800, 700}, {1600, 760}, {1560, 1300}, {840, 1250}};
    cv::fillConvexPoly(f, quad, cv::Scalar(200), cv::LINE_AA);
    cv::circle(f, {1200, 1000}, 60, cv::Scalar(40), cv::FILLED, cv::LINE_AA);
    cv::GaussianBlur(f, f, cv::Size(), 1.2);
    cv::Mat n(kFrame, CV_16S);
    cv::randn(n, 0, 3);
    cv::Mat g;
    f.convertTo(g, CV_16S);
    g += n;
    g.convertTo(f, CV_8U);
    return f;
  }();
  return frame;
}

void BM_PolygonCorners_Quad(benchmark::State& state) {
  const cv::Mat& f = shapes_frame();
  const std::vector<Eigen::Vector2d> predicted = {{802, 698}, {1598, 763}, {1562, 1297}, {838, 1252}};
  for (auto _ : state) benchmark::DoNotOptimize(extract_polygon_corners(f, predicted));
}
BENCHMARK(BM_PolygonCorners_Quad)->Unit(benchmark::kMillisecond);

void BM_CircleEdge_Hole60px(benchmark::State& state) {
  const cv::Mat& f = shapes_frame();
  EllipseSearch s;
  s.centre = {1202, 998};
  s.semi_major_px = 63;
  s.semi_minor_px = 58;
  s.polarity = 1;
  for (auto _ : state) benchmark::DoNotOptimize(extract_circle_edge(f, s));
}
BENCHMARK(BM_CircleEdge_Hole60px)->Unit(benchmark::kMillisecond);

void BM_OtsuRegion_Roi1000x800(benchmark::State& state) {
  const cv::Mat& f = shapes_frame();
  RegionSearch s;
  s.roi = cv::Rect(700, 600, 1000, 800);
  s.part_is_dark = false;
  for (auto _ : state) benchmark::DoNotOptimize(segment_otsu_region(f, s));
}
BENCHMARK(BM_OtsuRegion_Roi1000x800)->Unit(benchmark::kMillisecond);

void BM_OtsuRegion_FullFrame(benchmark::State& state) {
  const cv::Mat& f = shapes_frame();
  RegionSearch s;
  s.part_is_dark = false;
  for (auto _ : state) benchmark::DoNotOptimize(segment_otsu_region(f, s));
}
BENCHMARK(BM_OtsuRegion_FullFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
