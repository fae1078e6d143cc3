// The simulated bench's cameras: frames rendered from the true world and formed into microscope
// images, reproducible, following the stages, with their truth.
#include "hw/simulated_bench.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "core/units.h"
#include "hw/frame_recorder.h"
#include "render/egl_context.h"

namespace loupe::hw {
namespace {

std::filesystem::path bench_file(const std::string& name) {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return std::filesystem::absolute(std::filesystem::path(dir != nullptr ? dir : ".") / "assets/benches" / name);
}

GlContext& context() {
  static std::unique_ptr<EglContext> ctx = EglContext::create();
  return *ctx;
}

TEST(SimulatedBench, BackLitSideViewShowsDarkSilhouettesOnABrightField) {
  SimulatedBench bench(load_bench_config(bench_file("paper000.json")), &context());
  const Frame f = bench.camera("C2").grab();
  ASSERT_EQ(f.image.type(), CV_8UC1);
  ASSERT_EQ(f.image.size(), cv::Size(2448, 2050));
  // B hangs in the middle of the upper half, the field is bright around it.
  const double part = cv::mean(f.image(cv::Rect(1100, 300, 200, 200)))[0];
  const double field = cv::mean(f.image(cv::Rect(100, 300, 200, 200)))[0];
  EXPECT_LT(part, 30);
  EXPECT_GT(field, 120);
}

TEST(SimulatedBench, FramesAreReproducibleAndNoisy) {
  const BenchConfig config = load_bench_config(bench_file("paper002.json"));
  SimulatedBench a(config, &context());
  const Frame f0 = a.camera("CCD-3").grab();
  const Frame f1 = a.camera("CCD-3").grab();
  EXPECT_EQ(f1.frame_id, f0.frame_id + 1);
  EXPECT_GT(cv::norm(f0.image, f1.image, cv::NORM_L1), 0);  // fresh noise per frame
  SimulatedBench b(config, &context());
  const Frame g0 = b.camera("CCD-3").grab();
  EXPECT_EQ(cv::norm(f0.image, g0.image, cv::NORM_INF), 0);  // same seed, same frame
}

TEST(SimulatedBench, EyeInHandViewFollowsTheCarrier) {
  SimulatedBench bench(load_bench_config(bench_file("paper002.json")), &context());
  CameraDevice& cam = bench.camera("CCD-3");
  cam.set_roi({1000, 700, 400, 400});
  const Frame before = cam.grab();
  ASSERT_EQ(before.image.size(), cv::Size(400, 400));
  bench.motion().move_by("cx", um_to_mm(100));
  bench.settle();
  const Frame after = cam.grab();
  EXPECT_GT(after.timestamp_s, before.timestamp_s);
  // The rod stays, the camera moved 100 um in X: at ~4 um/px the image shifts ~25 px to the left.
  cv::Mat a, b;
  before.image.convertTo(a, CV_32F);
  after.image.convertTo(b, CV_32F);
  cv::Mat window;
  cv::createHanningWindow(window, a.size(), CV_32F);
  const cv::Point2d shift = cv::phaseCorrelate(a, b, window);
  EXPECT_NEAR(shift.x, -25.0, 3.0);
  EXPECT_NEAR(shift.y, 0.0, 3.0);
}

TEST(SimulatedBench, ExposureGainAndTruth) {
  SimulatedBench bench(load_bench_config(bench_file("paper002.json")), &context());
  CameraDevice& cam = bench.camera("CCD-1");
  cam.set_roi({900, 700, 600, 600});
  const double normal = cv::mean(cam.grab().image)[0];
  cam.set_exposure_us(5000);
  const double half = cv::mean(cam.grab().image)[0];
  EXPECT_NEAR(half / normal, 0.5, 0.1);
  EXPECT_THROW(cam.set_exposure_us(-1), Error);
  EXPECT_THROW(cam.set_roi({2400, 0, 100, 100}), Error);
  ASSERT_TRUE(cam.nominal_intrinsics());
  const Frame f = cam.grab();
  const nlohmann::json truth = bench.frame_truth("CCD-1", f);
  EXPECT_EQ(truth["frame"]["frame_id"], f.frame_id);
  EXPECT_TRUE(truth["cameras"].contains("CCD-1"));
  EXPECT_TRUE(truth["models"].contains("rod"));
  // The truth is not the nominal.
  EXPECT_NE(truth["cameras"]["CCD-1"]["K"][0][0].get<double>(), cam.nominal_intrinsics()->pinhole().fx);
}

TEST(SimulatedBench, RecordedFramesCarryTheirTruth) {
  SimulatedBench bench(load_bench_config(bench_file("paper002.json")), &context());
  CameraDevice& cam = bench.camera("CCD-2");
  cam.set_roi({1000, 800, 300, 200});
  const auto dir = std::filesystem::temp_directory_path() / ("loupe_rec_" + std::to_string(::getpid()));
  {
    FrameRecorder recorder(dir);
    for (int i = 0; i < 2; ++i) {
      const Frame f = cam.grab();
      recorder.record(f, bench.frame_truth("CCD-2", f));
      bench.wait(0.1);
    }
  }
  for (int i = 0; i < 2; ++i) {
    const auto truth_file = dir / ("frame_00000" + std::to_string(i) + ".truth.json");
    ASSERT_TRUE(std::filesystem::exists(truth_file));
    std::ifstream in(truth_file);
    const nlohmann::json truth = nlohmann::json::parse(in);
    EXPECT_EQ(truth["frame"]["frame_id"], i);
    EXPECT_NEAR(truth["time_s"].get<double>(), 0.1 * i, 1e-9);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace loupe::hw
