// The workstation on a hardware bench: SHOT stage controllers (the controller simulator on a
// pseudo-terminal) and a GenICam camera (Aravis's fake camera). A jog sends the right command on
// the serial line, the camera's frames reach the view, the emergency stop sends the controller's
// stop command and latches, and a procedure without its calibration is refused with the reason.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "assembly/workstation.h"
#include "assembly/eventually.h"
#include "assembly/test_folders.h"
#include "hw/fake_gv_camera.h"
#include "hw/shot_simulator.h"

namespace loupe::assembly {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::Not;

using loupe::testing::eventually;

// Paper 002's scene with a carrier of one SHOT axis and CCD-3 on an Aravis camera (by default
// Aravis's in-process fake).
std::filesystem::path hardware_bench_file(const std::filesystem::path& dir, const std::string& port,
                                          const std::string& camera_device = "Fake_1") {
  const char* src = std::getenv("LOUPE_SOURCE_DIR");
  const nlohmann::json axis = {{"name", "cx"},          {"type", "translation"},       {"direction", {1, 0, 0}},
                               {"resolution_um", 0.5},  {"soft_limits_mm", {-2, 2}}, {"max_step_mm", 1.0}};
  const nlohmann::json bench = {
      {"name", "hardware test bench"},
      {"scene", (std::filesystem::path(src ? src : ".") / "assets/scenes/paper002.json").string()},
      {"stages", {{{"name", "carrier"}, {"role", "carrier"}, {"axes", {axis}}}}},
      {"hardware",
       {{"cameras", {{{"name", "CCD-3"}, {"driver", "aravis"}, {"device", camera_device}, {"timeout_s", 0.5}}}},
        {"axes", {{{"name", "cx"}, {"driver", "shot"}, {"port", port}, {"channel", 1}, {"pulses_per_um", 2},
                   {"timeout_ms", 300}}}}}}};
  std::filesystem::create_directories(dir);
  const auto path = dir / "bench.json";
  std::ofstream(path) << bench.dump(1);
  return path;
}

TEST(WorkstationOnHardware, JogFramesAndEmergencyStopReachTheDevices) {
  hw::ShotSimulator controller;
  const auto dir = testing::fresh_dir("hardware_bench");
  WorkstationOptions o;
  o.bench.bench_file = hardware_bench_file(dir, controller.device_path());
  o.bench.procedure = "peg002";
  auto ws = std::make_unique<Workstation>(o);
  ASSERT_TRUE(eventually([&] { return ws->state().ready || !ws->state().error.empty(); }, 30));
  ASSERT_TRUE(ws->state().ready) << ws->state().error;
  EXPECT_FALSE(ws->state().simulated);
  ASSERT_TRUE(eventually([&] { return ws->feed("CCD-3").view != nullptr; }, 30)) << "no frame from the fake camera";
  EXPECT_FALSE(ws->feed("CCD-3").full->empty());

  std::uint64_t done = ws->state().commands_done;
  ws->jog("cx", 0.010);  // 10 um at 2 pulses/um
  ASSERT_TRUE(eventually([&] { return ws->state().commands_done > done; }, 10));
  EXPECT_THAT(controller.received_commands(), Contains("A:1+P20"));

  ws->emergency_stop("test");
  EXPECT_THAT(controller.received_commands(), Contains("L:E"));
  ASSERT_TRUE(ws->state().fault);
  const auto sent = controller.received_commands().size();
  done = ws->state().commands_done;
  ws->jog("cx", 0.010);
  ASSERT_TRUE(eventually([&] { return ws->state().commands_done > done; }, 10));
  // Only status queries may follow; no move command.
  for (std::size_t i = sent; i < controller.received_commands().size(); ++i) {
    EXPECT_THAT(controller.received_commands()[i], Not(HasSubstr("A:"))) << "moved while the fault was latched";
  }

  // peg002 on hardware needs CCD-3's intrinsics from a calibration set: refused, saying so.
  ws->clear_fault();
  done = ws->state().commands_done;
  ws->start_procedure("peg002", true);
  ASSERT_TRUE(eventually([&] { return ws->state().commands_done > done + 1; }, 10));
  EXPECT_THAT(ws->state().message, HasSubstr("calibration set"));
  EXPECT_FALSE(ws->state().procedure);
  ws.reset();
  std::filesystem::remove_all(dir);
}

// A GigE camera that vanishes mid-stream (the fake camera's process killed): the view says which
// camera failed and why, within its timeout, the window keeps running, and the stages still
// answer: a jog moves and the emergency stop stops.
TEST(WorkstationOnHardware, ACameraVanishingMidStreamIsShownAndTheStagesStillAnswer) {
  const std::string binary = loupe::testing::FakeGvCamera::find_binary();
  if (binary.empty()) GTEST_SKIP() << loupe::testing::FakeGvCamera::kBinary << " is not installed (aravis-tools)";
  loupe::testing::FakeGvCamera camera(binary, "WS01");
  ASSERT_TRUE(camera.started());
  hw::ShotSimulator controller;
  const auto dir = testing::fresh_dir("vanishing_camera");
  WorkstationOptions o;
  o.bench.bench_file = hardware_bench_file(dir, controller.device_path(), "127.0.0.1");
  o.bench.procedure = "peg002";
  std::unique_ptr<Workstation> ws;
  // The child needs a moment to listen: the bench opens once it answers.
  for (int attempt = 0; attempt < 20; ++attempt) {
    ws = std::make_unique<Workstation>(o);
    ASSERT_TRUE(eventually([&] { return ws->state().ready || !ws->state().error.empty(); }, 30));
    if (ws->state().ready) break;
    ws.reset();
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  ASSERT_TRUE(ws && ws->state().ready);
  ASSERT_TRUE(eventually([&] { return ws->feed("CCD-3").view != nullptr; }, 30)) << "no frame from the GigE camera";
  EXPECT_TRUE(ws->feed("CCD-3").error.empty()) << ws->feed("CCD-3").error;

  camera.kill();
  ASSERT_TRUE(eventually([&] { return !ws->feed("CCD-3").error.empty(); }, 10)) << "the vanished camera was not noticed";
  EXPECT_THAT(ws->feed("CCD-3").error, HasSubstr("127.0.0.1"));
  EXPECT_TRUE(ws->state().ready);

  std::uint64_t done = ws->state().commands_done;
  ws->jog("cx", 0.010);
  ASSERT_TRUE(eventually([&] { return ws->state().commands_done > done; }, 10));
  EXPECT_THAT(controller.received_commands(), Contains("A:1+P20"));
  ws->emergency_stop("test");
  EXPECT_THAT(controller.received_commands(), Contains("L:E"));
  EXPECT_TRUE(ws->state().fault);
  ws.reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace loupe::assembly
