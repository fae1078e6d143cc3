// `loupe stage` as a user runs it, against a SHOT controller simulated in this test process on a
// pseudo-terminal: JSON status, moves, and the exit code and message when the controller refuses
// or stays silent.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "app/run_loupe.h"
#include <sys/wait.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "hw/shot_simulator.h"

namespace loupe {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

using testing::CommandResult;
using testing::run_loupe;

class StageCli : public ::testing::Test {
 protected:
  StageCli() : sim_(options()) {}
  static hw::ShotSimulatorOptions options() {
    hw::ShotSimulatorOptions o;
    o.manual_clock = true;  // moves stay busy until the test advances time
    o.initial_positions_pulses = {-100, 1000};
    return o;
  }
  // `loupe stage` on the simulator's port with a short reply timeout, then `rest`.
  CommandResult stage(const std::string& rest) {
    return run_loupe("stage --backend shot --port " + sim_.device_path() + " --timeout-ms 200 " + rest);
  }
  hw::ShotSimulator sim_;
};

TEST_F(StageCli, StatusPrintsJson) {
  const CommandResult r = stage("status");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j.at("positions_pulses"), nlohmann::json::array({-100, 1000}));
  EXPECT_EQ(j.at("busy"), false);
  EXPECT_EQ(j.at("limits"), nlohmann::json::array({false, false}));
  EXPECT_EQ(j.at("command_error"), false);
  EXPECT_EQ(j.at("port"), sim_.device_path());
}

TEST_F(StageCli, MovesHomesAndStops) {
  CommandResult r = stage("--axis 1 move --pulses 1000");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = stage("--axis 2 move --to-pulses -500");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(stage("status").output);
  EXPECT_EQ(j.at("busy"), true);
  sim_.advance_time(std::chrono::seconds(2));
  EXPECT_EQ(sim_.positions_pulses(), (std::array<std::int64_t, 2>{900, -500}));
  ASSERT_EQ(stage("--axis 2 home").exit_code, 0);
  ASSERT_EQ(stage("stop").exit_code, 0);
  const auto commands = sim_.received_commands();
  EXPECT_THAT(commands, ElementsAre("M:1+P1000", "G:", "A:2-P500", "G:", "Q:", "H:2", "L:W"));
}

TEST_F(StageCli, RefusalIsExitOneWithTheReason) {
  sim_.inject_fault(hw::ShotFault::kAnswerNg);
  const CommandResult r = stage("--axis 1 move --pulses 5");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("SHOT controller on " + sim_.device_path() + ": `M:1+P5` answered NG"));
}

TEST_F(StageCli, SilenceIsExitOneWithinTheTimeout) {
  sim_.inject_fault(hw::ShotFault::kSilent, true);
  const auto start = std::chrono::steady_clock::now();
  const CommandResult r = stage("status");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(3));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("`Q:` got no reply within 200 ms"));
}

TEST_F(StageCli, GarbledStatusIsExitOne) {
  sim_.inject_fault(hw::ShotFault::kGarble);
  const CommandResult r = stage("status");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("malformed reply"));
}

TEST_F(StageCli, UsageMistakesAreRefusedBeforeAnythingIsSent) {
  EXPECT_NE(stage("move --pulses 5").exit_code, 0);                          // no --axis
  EXPECT_NE(stage("--axis 1 move").exit_code, 0);                            // no amount
  EXPECT_NE(stage("--axis 1 move --pulses 5 --to-pulses 6").exit_code, 0);   // both
  EXPECT_NE(stage("--axis 3 home").exit_code, 0);
  EXPECT_NE(run_loupe("stage --backend pi --port /dev/null status").exit_code, 0);
  EXPECT_TRUE(sim_.received_commands().empty());
  const CommandResult r = run_loupe("stage --backend shot --port /dev/loupe-no-such-port status");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("serial port /dev/loupe-no-such-port: cannot open"));
}

}  // namespace
}  // namespace loupe
