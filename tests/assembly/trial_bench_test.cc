// The benches Monte-Carlo trials make: `loupe trials --deviation-scale K` makes each bench K times
// farther from nominal than its file declares, but where align000 feeds its parts is not a
// tolerance of the bench and stays as asked.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "assembly/align000_trial.h"
#include "hw/bench_config.h"

namespace loupe::assembly {
namespace {

std::filesystem::path bench_file(const std::string& name) {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return std::filesystem::path(dir != nullptr ? dir : ".") / "assets/benches" / name;
}

TEST(Align000TrialBench, TheFeedingSpreadStaysAsAskedWhateverTheDeviationScale) {
  hw::BenchConfig base = hw::load_bench_config(bench_file("paper000.json"));
  Align000TrialOptions options;
  options.initial_rotation_sigma_deg = 0.05;
  options.initial_position_sigma_mm = 0.015;
  for (double scale : {1.0, 3.0, 0.5}) {
    base.truth.deviation_scale = scale;
    const hw::TruthDeviations made = align000_trial_bench(base, 17, options).truth.as_made();
    EXPECT_DOUBLE_EQ(made.part_rotation_deg, 0.05) << scale;
    EXPECT_DOUBLE_EQ(made.part_position_mm, 0.015) << scale;
    // ... while the cameras, optics and stages are made `scale` times worse than declared.
    EXPECT_DOUBLE_EQ(made.camera_rotation_deg, scale * base.truth.camera_rotation_deg) << scale;
    EXPECT_DOUBLE_EQ(made.axis_misalignment_deg, scale * base.truth.axis_misalignment_deg) << scale;
  }
}

}  // namespace
}  // namespace loupe::assembly
