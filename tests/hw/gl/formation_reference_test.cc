// The simulated microscope's images stay what they were when image formation is made faster:
// every camera of both example benches, formed without noise from the same rendering, against the
// frames that the formation of commit acc99ed (before the speed work of issue 17) gave, kept in
// tests/hw/gl/formation_reference/. Rewrite them (only after a deliberate change to the optics)
// with LOUPE_WRITE_FORMATION_REFERENCE=1.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "hw/bench_config.h"
#include "hw/image_formation.h"
#include "hw/simulated_world.h"
#include "render/egl_context.h"
#include "render/renderer.h"

namespace loupe::hw {
namespace {

std::filesystem::path source_dir() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return std::filesystem::absolute(dir != nullptr ? dir : ".");
}

struct Case {
  std::string bench, camera;
};

std::string PrintToString(const Case& c) { return c.bench + "_" + c.camera; }

ImagingOptions noise_free_options(const BenchConfig& config, const std::string& camera) {
  ImagingOptions o = imaging_options_for(config, camera);
  o.sensor.shot_noise = o.sensor.read_noise = false;
  return o;
}

// Sub-pixel positions where a row (or column) crosses `level` steeply (>= min_slope DN/px), with
// the crossing's sign; a shading gradient that crosses it slowly is not an edge. A sample exactly
// at the level counts as above it: an edge whose grey value lands on the level is still an edge.
struct Crossing {
  double at;
  bool rising;
};
std::vector<Crossing> crossings(const cv::Mat& line, double level, double min_slope) {
  std::vector<Crossing> out;
  for (int i = 0; i + 1 < line.cols; ++i) {
    const double a = line.at<std::uint8_t>(0, i), b = line.at<std::uint8_t>(0, i + 1);
    if ((a < level) == (b < level) || std::abs(b - a) < min_slope) continue;
    out.push_back({i + (level - a) / (b - a), b > a});
  }
  return out;
}

struct EdgeShift {
  int edges = 0, matched = 0;
  double sum_abs = 0.0, max_abs = 0.0;
};
void compare_lines(const cv::Mat& ref, const cv::Mat& now, double level, EdgeShift& s) {
  // An edge of the reference (>= 8 DN/px) is found again where the new frame crosses the level
  // near it at half that slope or more: one just at the threshold may fall a little below it.
  const std::vector<Crossing> r = crossings(ref, level, 8.0), n = crossings(now, level, 4.0);
  for (const Crossing& c : r) {
    ++s.edges;
    double best = 1.5;
    for (const Crossing& d : n)
      if (d.rising == c.rising) best = std::min(best, std::abs(d.at - c.at));
    if (best >= 1.5) continue;
    ++s.matched;
    s.sum_abs += best;
    s.max_abs = std::max(s.max_abs, best);
  }
}

class FormationReference : public ::testing::TestWithParam<Case> {};

TEST_P(FormationReference, NoiseFreeFrameMatchesTheReference) {
  const Case& c = GetParam();
  const BenchConfig config = load_bench_config(source_dir() / "assets/benches" / (c.bench + ".json"));
  const SimulatedWorld world(config);
  const ImagingOptions options = noise_free_options(config, c.camera);
  static std::unique_ptr<EglContext> context = EglContext::create();
  Renderer renderer(*context);
  const Scene scene = world.true_scene();
  RenderRequest request;  // as SimulatedCamera::grab asks
  request.color = options.illumination == Illumination::kRingLight;
  request.depth = request.mask = request.coverage = true;
  RenderResult rendering;
  renderer.render_into(scene, scene.camera(c.camera), request, rendering);
  const cv::Mat frame = ImageFormer(world.true_camera(c.camera), options).form(rendering, 0);

  const std::filesystem::path file =
      source_dir() / "tests/hw/gl/formation_reference" / (c.bench + "_" + c.camera + ".png");
  if (std::getenv("LOUPE_WRITE_FORMATION_REFERENCE") != nullptr) {
    std::filesystem::create_directories(file.parent_path());
    ASSERT_TRUE(cv::imwrite(file.string(), frame));
    GTEST_SKIP() << "wrote " << file;
  }
  const cv::Mat ref = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(ref.empty()) << "no reference frame " << file;
  ASSERT_EQ(ref.size(), frame.size());

  const double rms = cv::norm(ref, frame, cv::NORM_L2) / std::sqrt(static_cast<double>(ref.total()));
  EXPECT_LE(rms, 1.0) << "rms difference in grey levels";

  // Edges: crossings of the levels a quarter, half and three quarters of the way from the frame's
  // dark end to its bright end, along every 8th row and column.
  double lo, hi;
  cv::minMaxLoc(ref, &lo, &hi);
  EdgeShift s;
  const cv::Mat ref_t = ref.t(), frame_t = frame.t();
  for (double q : {0.25, 0.5, 0.75}) {
    const double level = lo + q * (hi - lo);
    for (int y = 0; y < ref.rows; y += 8) compare_lines(ref.row(y), frame.row(y), level, s);
    for (int x = 0; x < ref.cols; x += 8) compare_lines(ref_t.row(x), frame_t.row(x), level, s);
  }
  ASSERT_GT(s.edges, 50) << "the reference shows too few edges to compare";
  EXPECT_GE(s.matched, 0.99 * s.edges) << s.matched << " of " << s.edges << " edges found again";
  EXPECT_LE(s.sum_abs / std::max(s.matched, 1), 0.05) << "mean edge shift (px)";
  EXPECT_LE(s.max_abs, 0.3) << "largest edge shift (px)";
  RecordProperty("rms_dn", std::to_string(rms));
  RecordProperty("edges", s.edges);
  RecordProperty("mean_edge_shift_px", std::to_string(s.sum_abs / std::max(s.matched, 1)));
}

INSTANTIATE_TEST_SUITE_P(EveryBenchCamera, FormationReference,
                         ::testing::Values(Case{"paper000", "C1"}, Case{"paper000", "C2"}, Case{"paper000", "C3"},
                                           Case{"paper002", "CCD-1"}, Case{"paper002", "CCD-2"},
                                           Case{"paper002", "CCD-3"}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           std::string name = info.param.bench + "_" + info.param.camera;
                           for (char& ch : name)
                             if (ch == '-') ch = '_';
                           return name;
                         });

}  // namespace
}  // namespace loupe::hw
