// A hardware bench from a bench file: SHOT stage controllers (here the controller simulator on a
// pseudo-terminal) and a GenICam camera (Aravis's in-process fake camera), behind the same Bench
// interface and motion layer as the simulated bench.
#include "hw/hardware_bench.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <thread>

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

  // `camera`: CCD-3's entry of hardware.cameras (default: Aravis's in-process fake).
  std::filesystem::path write_bench(const std::string& port, const nlohmann::json& camera = nullptr) {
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
         {{"cameras", {camera.is_null() ? nlohmann::json{{"name", "CCD-3"}, {"driver", "aravis"}, {"device", "Fake_1"}}
                                         : camera}},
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

// The watchdog (hw/device_watchdog.h) over a driver call that really hangs: the image-sequence
// camera's second frame is a FIFO nobody writes, so reading it blocks in open(2), past any
// timeout of the driver's. Within the camera's limit (0.5 s timeout + 2 s) the watchdog stops the
// stage that is moving, latches a fault naming the camera, and every later move is refused; the
// hung call itself ends when the FIFO is opened for writing.
TEST_F(HardwareBenchTest, AHungCameraCallStopsTheStagesAndNamesTheCamera) {
  const std::filesystem::path frames = dir_ / "frames";
  std::filesystem::create_directories(frames);
  cv::imwrite((frames / "0.png").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(40)));
  cv::imwrite((frames / "1.png").string(), cv::Mat(8, 8, CV_8UC1, cv::Scalar(50)));
  std::ofstream(frames / "frames.csv") << "frame_id,timestamp_s,file\n0,0.0,0.png\n1,0.1,1.png\n";
  const nlohmann::json camera = {{"name", "CCD-3"}, {"driver", "sequence"}, {"device", frames.string()}, {"timeout_s", 0.5}};
  ShotSimulatorOptions slow;
  slow.speed = {10, 500, 10};  // pulses per second: the move below takes 4 s
  ShotSimulator stages(slow);
  auto bench = open_bench(load_bench_config(write_bench(stages.device_path(), camera)));
  std::filesystem::remove(frames / "1.png");
  ASSERT_EQ(::mkfifo((frames / "1.png").c_str(), 0644), 0);
  bench->camera("CCD-3").grab();  // frame 0

  bench->motion().move_by("cx", 1.0);  // 2000 pulses
  const auto start = std::chrono::steady_clock::now();
  std::string grab_error;
  std::thread grabbing([&] {
    try {
      bench->camera("CCD-3").grab();  // frame 1: hangs
    } catch (const Error& e) {
      grab_error = e.what();
    }
  });
  while (!bench->motion().fault() && std::chrono::steady_clock::now() - start < std::chrono::seconds(10)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(bench->motion().fault()) << "the watchdog did not trip";
  EXPECT_THAT(*bench->motion().fault(), HasSubstr("watchdog: camera 'CCD-3' gave no answer within"));
  EXPECT_GT(waited, 2.4);
  EXPECT_LT(waited, 4.0);
  // Latched first, then the axes are told (each on a thread of its own, within a second).
  const auto told = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (stages.busy() && std::chrono::steady_clock::now() < told) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_THAT(stages.received_commands(), Contains("L:E"));
  EXPECT_FALSE(stages.busy());
  EXPECT_LT(stages.positions_pulses()[0], 2000);
  EXPECT_THROW(bench->motion().move_by("cy", 0.1), MotionRefused);

  // The hung call ends (an empty FIFO reads as no image) with an error of its own.
  const int writer = ::open((frames / "1.png").c_str(), O_WRONLY);
  ASSERT_GE(writer, 0);
  ::close(writer);
  grabbing.join();
  EXPECT_THAT(grab_error, HasSubstr("1.png"));
  EXPECT_EQ(static_cast<const HardwareBench&>(*bench).watchdog().trips(), 1);
}

}  // namespace
}  // namespace loupe::hw
