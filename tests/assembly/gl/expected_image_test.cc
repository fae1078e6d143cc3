// The expected image (analysis by synthesis): of the scene the bench really holds, it is the frame
// the simulated camera takes, pixel for pixel; of a believed scene, the same optics; an unknown
// camera is refused.
#include "assembly/expected_image.h"

#include <gtest/gtest.h>

#include <memory>
#include <opencv2/core.hpp>

#include "assembly/test_folders.h"
#include "core/error.h"
#include "hw/simulated_bench.h"
#include "render/egl_context.h"

namespace loupe::assembly {
namespace {

TEST(ExpectedImage, OfTheTrueSceneIsTheFrameTheSimulatedCameraTakes) {
  auto context = EglContext::create();
  const hw::BenchConfig config = hw::load_bench_config(testing::source_dir() / "assets/benches/paper000.json");
  hw::SimulatedBench bench(config, context.get());
  ExpectedImager imager(*context, config);
  for (const std::string camera : {"C1", "C2"}) {  // ring light and back light
    const cv::Mat frame = bench.camera(camera).grab().image;  // its first frame: frame index 0
    const cv::Mat expected = imager.function()(bench.world().true_scene(), camera);
    ASSERT_EQ(expected.type(), CV_8UC1);
    ASSERT_EQ(expected.size(), frame.size());
    EXPECT_EQ(cv::countNonZero(expected != frame), 0) << camera;
  }
  // The bench file's (nominal) scene differs from the bench as made: the parts and cameras are
  // elsewhere by tens of pixels (both images with the noise of frame index 0).
  cv::Mat difference;
  cv::absdiff(imager.image(bench.world().nominal_scene(), "C2"), imager.image(bench.world().true_scene(), "C2"),
              difference);
  EXPECT_GT(cv::countNonZero(difference > 40), 10000);
  EXPECT_THROW(imager.image(bench.world().nominal_scene(), "C9"), Error);
}

}  // namespace
}  // namespace loupe::assembly
