// The simulated world with its stages over the real SHOT serial driver (hardware in the loop):
// the same moves give the same world as the direct drives, every command crosses the serial line,
// and a contact or an emergency stop reaches the drives through the simulated controllers.
#include "hw/serial_stages.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "core/units.h"
#include "hw/simulated_world.h"

namespace loupe::hw {
namespace {

using ::testing::HasSubstr;

BenchConfig bench(const std::string& name, bool serial) {
  const char* dir = std::getenv("LOUPE_SOURCE_DIR");
  BenchConfig c = load_bench_config(std::filesystem::path(dir != nullptr ? dir : ".") / "assets/benches" / name);
  c.serial_stages = serial;
  return c;
}

// Some moves of every kind of axis, each settled.
void some_moves(SimulatedWorld& world) {
  world.motion().move_by("mx", um_to_mm(150));
  world.motion().move_to("my", -0.0423);
  world.motion().move_by("rz", deg_to_rad(0.3));
  world.motion().move_by("f2", um_to_mm(-37));
  world.settle();
  world.motion().move_by("mx", um_to_mm(-20));  // back through the backlash
  world.settle();
}

TEST(SerialStages, TheSameMovesGiveTheSameWorldAsTheDirectDrives) {
  SimulatedWorld direct(bench("paper000.json", false));
  SimulatedWorld serial(bench("paper000.json", true));
  ASSERT_EQ(direct.serial_stages(), nullptr);
  ASSERT_NE(serial.serial_stages(), nullptr);
  some_moves(direct);
  some_moves(serial);
  EXPECT_EQ(serial.clock().now_s(), direct.clock().now_s());
  for (const auto& axis : direct.motion().axis_names()) {
    EXPECT_NEAR(serial.motion().status(axis).position, direct.motion().status(axis).position, 1e-12) << axis;
    EXPECT_EQ(serial.truth_json()["axes"][axis], direct.truth_json()["axes"][axis]) << axis;
  }
}

TEST(SerialStages, EveryAxisIsAChannelOfASimulatedControllerOnAPty) {
  SimulatedWorld world(bench("paper000.json", true));
  SerialStages& serial = *world.serial_stages();
  const auto ports = serial.ports();
  EXPECT_EQ(ports.size(), 7u);  // mx my | mz | rx ry | rz | f1 | f2 | f3
  EXPECT_EQ(serial.port("mx"), serial.port("my"));
  EXPECT_NE(serial.port("mx"), serial.port("mz"));
  EXPECT_THAT(serial.port("rz"), HasSubstr("/dev/pts/"));
  world.motion().move_by("my", um_to_mm(12));
  // One pulse is one step of the drive: 12 um is 12 pulses on channel 2.
  const auto commands = serial.controller("my").received_commands();
  EXPECT_NE(std::find(commands.begin(), commands.end(), "A:2+P12"), commands.end());
  EXPECT_EQ(commands.back(), "G:");
  world.settle();
  EXPECT_EQ(serial.controller("my").positions_pulses()[1], 12);
  EXPECT_THROW(serial.controller("nope"), Error);
}

TEST(SerialStages, AContactStopsEveryDriveThroughItsController) {
  // paper 000's bench holds B tilted over A: lowering it ends in a contact.
  SimulatedWorld world(bench("paper000.json", true));
  world.motion().move_by("mz", -1.0);
  world.motion().move_by("f1", 1.0);  // another controller, moving at the time
  world.settle();
  ASSERT_TRUE(world.contact());
  ASSERT_TRUE(world.motion().fault());
  EXPECT_THAT(*world.motion().fault(), HasSubstr("contact:"));
  EXPECT_EQ(world.motion().fault()->find("stopping failed"), std::string::npos) << *world.motion().fault();
  for (const auto& axis : world.motion().axis_names()) EXPECT_FALSE(world.motion().status(axis).moving) << axis;
  EXPECT_LT(world.motion().status("f1").position, 1.0);  // stopped on the way
  EXPECT_EQ(world.serial_stages()->controller("f1").received_commands().back(), "Q:");
}

TEST(SerialStages, AControllerThatStopsAnsweringFailsTheCommandNamingAxisAndPortAndTheOthersStop) {
  SimulatedWorld world(bench("paper002.json", true));
  SerialStages& serial = *world.serial_stages();
  world.motion().move_by("fc1", 0.5);
  world.advance(0.05);
  serial.controller("cx").inject_fault(ShotFault::kSilent, true);
  try {
    world.motion().move_by("cx", 0.1);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("SHOT axis 'cx': SHOT controller on " + serial.port("cx")));
    EXPECT_THAT(e.what(), HasSubstr("got no reply within 1000 ms"));
  }
  world.motion().emergency_stop("the stage controller of 'cx' did not answer");
  const std::string fault = world.motion().fault().value_or("");
  EXPECT_THAT(fault, HasSubstr("stopping failed: SHOT axis 'cx'"));
  EXPECT_FALSE(serial.controller("fc1").busy());
  EXPECT_LT(serial.controller("fc1").positions_pulses()[0], 500);
}

}  // namespace
}  // namespace loupe::hw
