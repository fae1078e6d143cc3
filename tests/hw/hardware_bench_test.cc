// A hardware bench from a bench file: SHOT stage controllers (here the controller simulator on a
// pseudo-terminal) and a GenICam camera (Aravis's in-process fake camera), behind the same Bench
// interface and motion layer as the simulated bench.
#include "hw/hardware_bench.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "core/units.h"
#include "hw/microgripper.h"
#include "hw/shot_simulator.h"

namespace loupe::hw {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;

std::filesystem::path source_dir() {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  return std::filesystem::absolute(dir != nullptr ? dir : ".");
}

class HardwareBenchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("loupe_hwbench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path write_bench(const std::string& port) {
    auto axis = [](const char* name, double soft) {
      return nlohmann::json{{"name", name}, {"type", "translation"}, {"direction", {1, 0, 0}},
                            {"resolution_um", 0.5}, {"soft_limits_mm", {-soft, soft}}, {"max_step_mm", 2.0}};
    };
    nlohmann::json j = {
        {"name", "test bench"},
        {"scene", (source_dir() / "assets/scenes/paper002.json").string()},
        {"stages", {{{"name", "carrier"}, {"role", "carrier"}, {"axes", {axis("cx", 5), axis("cy", 5)}}},
                    {{"name", "gripper"}, {"role", "gripper"},
                     {"axes", {{{"name", "jaws"}, {"type", "translation"}, {"direction", {0, 1, 0}},
                                {"resolution_um", 0.5}, {"soft_limits_mm", {0, 0.25}}}}}}}},
        {"hardware",
         {{"cameras", {{{"name", "CCD-3"}, {"driver", "aravis"}, {"device", "Fake_1"}}}},
          {"axes", {{{"name", "cx"}, {"driver", "shot"}, {"port", port}, {"channel", 1}, {"pulses_per_um", 2}, {"timeout_ms", 300}},
                    {{"name", "cy"}, {"driver", "shot"}, {"port", port}, {"channel", 2}, {"pulses_per_um", 2}, {"timeout_ms", 300}},
                    {{"name", "jaws"}, {"driver", "shot"}, {"port", jaws_.device_path()}, {"channel", 1},
                     {"pulses_per_um", 4}, {"timeout_ms", 300}}}}}}};
    const auto path = dir_ / "bench.json";
    std::ofstream(path) << j.dump(1);
    return path;
  }

  std::filesystem::path dir_;
  ShotSimulator stages_;
  ShotSimulator jaws_;
};

TEST_F(HardwareBenchTest, MovesGoThroughTheMotionLayerToTheController) {
  const BenchConfig config = load_bench_config(write_bench(stages_.device_path()));
  auto bench = open_bench(config);
  EXPECT_FALSE(bench->simulated());
  EXPECT_EQ(bench->stage(StageRole::kCarrier).axes, (std::vector<std::string>{"cx", "cy"}));
  bench->motion().move_by("cx", um_to_mm(150));
  bench->settle(5.0);
  EXPECT_EQ(stages_.positions_pulses()[0], 300);  // 150 um at 2 pulses/um
  EXPECT_NEAR(bench->motion().status("cx").position, 0.150, 1e-9);
  EXPECT_THAT(stages_.received_commands(), Contains("A:1+P300"));
  // Refused by the motion layer: nothing reaches the controller.
  const auto sent = stages_.received_commands().size();
  EXPECT_THROW(bench->motion().move_to("cy", 7.0), MotionRefused);
  EXPECT_EQ(stages_.received_commands().size(), sent);
}

TEST_F(HardwareBenchTest, GripperOpensAndCloses) {
  auto bench = open_bench(load_bench_config(write_bench(stages_.device_path())));
  Microgripper gripper(bench->motion(), bench->stage(StageRole::kGripper).axes.at(0), 0.2);
  gripper.open();
  bench->settle(5.0);
  EXPECT_NEAR(gripper.opening_mm(), 0.2, 1e-9);
  gripper.close();
  bench->settle(5.0);
  EXPECT_NEAR(gripper.opening_mm(), 0.0, 1e-9);
  EXPECT_THROW(Microgripper(bench->motion(), "jaws", 0.3), Error);  // beyond the soft limit
}

TEST_F(HardwareBenchTest, CameraDeliversFrames) {
  auto bench = open_bench(load_bench_config(write_bench(stages_.device_path())));
  ASSERT_EQ(bench->camera_names(), std::vector<std::string>{"CCD-3"});
  const Frame a = bench->camera("CCD-3").grab();
  const Frame b = bench->camera("CCD-3").grab();
  EXPECT_FALSE(a.image.empty());
  EXPECT_GT(b.frame_id, a.frame_id);
}

TEST_F(HardwareBenchTest, AControllerThatAnswersNgIsAnErrorNamingTheCommand) {
  auto bench = open_bench(load_bench_config(write_bench(stages_.device_path())));
  stages_.inject_fault(ShotFault::kAnswerNg, true, "A:");
  try {
    bench->motion().move_by("cx", 0.1);
    FAIL() << "NG was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("answered NG"));
  }
}

TEST_F(HardwareBenchTest, MissingDevicesAreNamed) {
  const auto path = write_bench("/dev/nonexistent-loupe-port");
  try {
    open_bench(load_bench_config(path));
    FAIL() << "opened a missing port";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/dev/nonexistent-loupe-port"));
  }
  // The same file still opens as a simulated bench.
  EXPECT_TRUE(open_bench(load_bench_config(path), /*simulate=*/true)->simulated());
}

}  // namespace
}  // namespace loupe::hw
