// The SHOT driver (SerialPort + ShotController + ShotAxis) against the simulated controller over a
// real pseudo-terminal: motion, limits, identification, and every fault the line can have. Replies
// time out after 200 ms, so a fault costs at most that; nothing may hang.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <thread>

#include "core/error.h"
#include "core/units.h"
#include "hw/shot_axis.h"
#include "hw/shot_controller.h"
#include "hw/shot_simulator.h"

namespace loupe::hw {
namespace {

using namespace std::chrono_literals;
using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;
using Pulses = std::array<std::int64_t, 2>;

constexpr auto kReplyTimeout = 200ms;

ShotSimulatorOptions manual_clock_options() {
  ShotSimulatorOptions o;
  o.manual_clock = true;
  o.speed = {100, 1000, 100};  // 1000 pulses per simulated second
  return o;
}

ShotControllerOptions test_controller_options() {
  ShotControllerOptions o;
  o.reply_timeout = kReplyTimeout;
  return o;
}

// The last `n` commands the simulator received.
std::vector<std::string> last_commands(const ShotSimulator& sim, std::size_t n) {
  const auto all = sim.received_commands();
  return {all.end() - static_cast<std::ptrdiff_t>(std::min(n, all.size())), all.end()};
}

// Runs `call`, which must throw loupe::Error, and returns its message; fails the test if it
// throws nothing or takes much longer than one reply timeout.
template <typename Call>
std::string error_of(Call call) {
  const auto start = Clock::now();
  try {
    call();
  } catch (const Error& e) {
    EXPECT_LT(Clock::now() - start, 2 * kReplyTimeout + 300ms) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no loupe::Error thrown";
  return {};
}

// A controller on a simulator whose time moves only when the test says so.
class ShotControllerTest : public ::testing::Test {
 protected:
  ShotControllerTest() : sim_(manual_clock_options()), controller_(sim_.device_path(), test_controller_options()) {}
  ShotSimulator sim_;
  ShotController controller_;
};

TEST_F(ShotControllerTest, Identifies) {
  EXPECT_EQ(controller_.name(), "SHOT-302GS");
  EXPECT_EQ(controller_.version(), "V2.04");
  EXPECT_EQ(controller_.port_path(), sim_.device_path());
  EXPECT_THAT(last_commands(sim_, 2), ElementsAre("?:N", "?:V"));
}

TEST_F(ShotControllerTest, RelativeMoveSendsMThenGAndRunsUntilArrived) {
  controller_.move_relative(1, 1000);
  EXPECT_THAT(last_commands(sim_, 2), ElementsAre("M:1+P1000", "G:"));
  EXPECT_TRUE(controller_.busy());
  EXPECT_TRUE(controller_.status().busy);
  sim_.advance_time(500ms);
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{500, 0}));
  sim_.advance_time(600ms);
  const shot::Status s = controller_.status();
  EXPECT_EQ(s.positions_pulses, (Pulses{1000, 0}));
  EXPECT_FALSE(s.busy);
  EXPECT_TRUE(s.ack1_ok);
  EXPECT_EQ(s.limits, shot::Limits::kNone);
  EXPECT_FALSE(controller_.busy());

  controller_.move_relative(1, -300);
  sim_.advance_time(1s);
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{700, 0}));
}

TEST_F(ShotControllerTest, AbsoluteAndTwoAxisMoves) {
  controller_.move_absolute(2, -500);
  EXPECT_THAT(last_commands(sim_, 2), ElementsAre("A:2-P500", "G:"));
  sim_.advance_time(1s);
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{0, -500}));
  controller_.move_absolute(2, -500);  // already there: nothing moves
  EXPECT_FALSE(controller_.busy());

  controller_.move_relative_both(1000, -500);
  EXPECT_THAT(last_commands(sim_, 2), ElementsAre("M:W+P1000-P500", "G:"));
  sim_.advance_time(2s);
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{1000, -1000}));
  controller_.move_absolute_both(-200, 300);
  EXPECT_THAT(last_commands(sim_, 2), ElementsAre("A:W-P200+P300", "G:"));
  sim_.advance_time(2s);
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{-200, 300}));
  EXPECT_EQ(sim_.positions_pulses(), (Pulses{-200, 300}));
}

TEST_F(ShotControllerTest, LogicalOriginAndHome) {
  controller_.move_relative(1, 1000);
  sim_.advance_time(1s);
  controller_.set_logical_origin(shot::Channel::kAxis1);
  EXPECT_EQ(last_commands(sim_, 1)[0], "R:1");
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{0, 0}));
  controller_.move_absolute(1, 500);  // 500 from the new origin
  sim_.advance_time(1s);
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{500, 0}));

  controller_.home(shot::Channel::kBoth);
  EXPECT_EQ(last_commands(sim_, 1)[0], "H:W");
  EXPECT_TRUE(controller_.busy());
  sim_.advance_time(2s);
  // Home is the mechanical origin, 1500 pulses back; it reads 0 again.
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{0, 0}));
  controller_.move_absolute(1, 100);
  sim_.advance_time(1s);
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{100, 0}));
}

TEST_F(ShotControllerTest, HomesFromWhereverTheAxesStart) {
  ShotSimulatorOptions o = manual_clock_options();
  o.initial_positions_pulses = {2000, -3000};
  ShotSimulator sim(o);
  ShotController controller(sim.device_path(), test_controller_options());
  EXPECT_EQ(controller.status().positions_pulses, (Pulses{2000, -3000}));
  controller.home(shot::Channel::kAxis2);
  EXPECT_EQ(last_commands(sim, 1)[0], "H:2");
  sim.advance_time(4s);
  EXPECT_EQ(controller.status().positions_pulses, (Pulses{2000, 0}));
}

TEST_F(ShotControllerTest, JogStopAndEmergencyStop) {
  controller_.jog(1, shot::Direction::kPositive);
  EXPECT_THAT(last_commands(sim_, 2), ElementsAre("J:1+", "G:"));
  sim_.advance_time(250ms);
  EXPECT_TRUE(controller_.busy());
  controller_.stop(shot::Channel::kAxis1);
  EXPECT_EQ(last_commands(sim_, 1)[0], "L:1");
  EXPECT_FALSE(controller_.busy());
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{250, 0}));
  sim_.advance_time(1s);
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{250, 0}));

  controller_.jog(2, shot::Direction::kNegative);
  EXPECT_THAT(last_commands(sim_, 2), ElementsAre("J:2-", "G:"));
  controller_.move_relative(1, 5000);
  sim_.advance_time(100ms);
  controller_.emergency_stop();
  EXPECT_EQ(last_commands(sim_, 1)[0], "L:E");
  EXPECT_FALSE(controller_.busy());
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{350, -100}));

  controller_.move_relative_both(100, 100);
  controller_.stop(shot::Channel::kBoth);
  EXPECT_EQ(last_commands(sim_, 1)[0], "L:W");
}

TEST_F(ShotControllerTest, SetsSpeed) {
  controller_.set_speed(2, {100, 2000, 50});
  EXPECT_EQ(last_commands(sim_, 1)[0], "D:2S100F2000R50");
  EXPECT_EQ(sim_.speed(2).fast_pps, 2000);
  EXPECT_EQ(sim_.speed(1).fast_pps, 1000);
  controller_.move_relative(2, 1000);
  sim_.advance_time(250ms);
  EXPECT_EQ(controller_.status().positions_pulses, (Pulses{0, 500}));
  EXPECT_THROW(controller_.set_speed(1, {3000, 2000, 50}), Error);  // refused before sending
}

TEST_F(ShotControllerTest, HardLimitSwitchesStopTheAxisAndShowInTheStatus) {
  ShotSimulatorOptions o = manual_clock_options();
  o.positive_limit_pulses[0] = 1500;
  o.negative_limit_pulses[1] = -100;
  ShotSimulator sim(o);
  ShotController controller(sim.device_path(), test_controller_options());

  controller.move_relative(1, 5000);
  sim.advance_time(3s);
  shot::Status s = controller.status();
  EXPECT_EQ(s.positions_pulses, (Pulses{1500, 0}));
  EXPECT_FALSE(s.busy);
  EXPECT_EQ(s.limits, shot::Limits::kAxis1);
  EXPECT_TRUE(s.at_limit(1));
  EXPECT_FALSE(s.at_limit(2));

  controller.jog(2, shot::Direction::kNegative);
  sim.advance_time(1s);
  s = controller.status();
  EXPECT_EQ(s.positions_pulses, (Pulses{1500, -100}));
  EXPECT_EQ(s.limits, shot::Limits::kBoth);

  controller.move_relative(1, -500);  // off the switch again
  sim.advance_time(1s);
  s = controller.status();
  EXPECT_EQ(s.limits, shot::Limits::kAxis2);
  EXPECT_EQ(s.positions_pulses[0], 1000);
}

TEST_F(ShotControllerTest, SoftLimitRefusalIsAnErrorNamingPortAndCommand) {
  ShotSimulatorOptions o = manual_clock_options();
  o.soft_positive_limit_pulses[0] = 1000;
  ShotSimulator sim(o);
  ShotController controller(sim.device_path(), test_controller_options());
  EXPECT_EQ(error_of([&] { controller.move_absolute(1, 2000); }),
            "SHOT controller on " + sim.device_path() + ": `A:1+P2000` answered NG");
  EXPECT_FALSE(controller.status().ack1_ok);  // ACK1 X after a refused command
  EXPECT_FALSE(sim.busy());
  controller.move_absolute(1, 1000);
  EXPECT_TRUE(controller.status().ack1_ok);
}

TEST_F(ShotControllerTest, MovingAMovingAxisIsRefused) {
  controller_.move_relative(1, 1000);
  EXPECT_THAT(error_of([&] { controller_.move_relative(1, 10); }), HasSubstr("`M:1+P10` answered NG"));
  controller_.move_relative(2, 10);  // the other axis is free
}

TEST_F(ShotControllerTest, NgOnGoNamesTheMoveItFollowed) {
  sim_.inject_fault(ShotFault::kAnswerNg, false, "G:");
  EXPECT_EQ(error_of([&] { controller_.move_relative(1, 1000); }),
            "SHOT controller on " + sim_.device_path() + ": `G:` (after `M:1+P1000`) answered NG");
  EXPECT_FALSE(sim_.busy());
}

struct FaultCase {
  ShotFault fault;
  const char* expected;  // part of the message
};

TEST_F(ShotControllerTest, EveryFaultOnEveryKindOfReplyIsAClearErrorWithinTheTimeout) {
  const FaultCase cases[] = {
      {ShotFault::kAnswerNg, "answered NG"},
      {ShotFault::kGarble, "\\x"},
      {ShotFault::kTruncate, "`"},
      {ShotFault::kSilent, "got no reply within 200 ms"},
  };
  const std::pair<const char*, std::function<void()>> calls[] = {
      {"`Q:`", [&] { controller_.status(); }},
      {"`!:`", [&] { controller_.busy(); }},
      {"`?:N`", [&] { controller_.name(); }},
      {"`H:1`", [&] { controller_.home(shot::Channel::kAxis1); }},
      {"`L:E`", [&] { controller_.emergency_stop(); }},
  };
  for (const auto& c : cases) {
    for (const auto& [command, call] : calls) {
      // A name cut short is still a name: truncation of ?: replies cannot be told.
      if (c.fault == ShotFault::kTruncate && std::string(command) == "`?:N`") continue;
      sim_.inject_fault(c.fault);
      const std::string message = error_of(call);
      EXPECT_THAT(message, AllOf(HasSubstr("SHOT controller on " + sim_.device_path()), HasSubstr(command),
                                 HasSubstr(c.expected)))
          << "fault " << static_cast<int>(c.fault);
      // The fault hit one command only: the next exchange is clean again.
      EXPECT_NO_THROW(controller_.status()) << "after " << message;
      sim_.advance_time(10s);
    }
  }
}

TEST_F(ShotControllerTest, GarbledAndTruncatedRepliesAreQuoted) {
  sim_.inject_fault(ShotFault::kGarble);
  EXPECT_THAT(error_of([&] { controller_.home(shot::Channel::kBoth); }),
              HasSubstr("`H:W` answered `\\x1A\\x1E` instead of OK"));
  sim_.inject_fault(ShotFault::kTruncate);
  EXPECT_THAT(error_of([&] { controller_.stop(shot::Channel::kBoth); }), HasSubstr("`L:W` answered `O` instead of OK"));
  sim_.inject_fault(ShotFault::kTruncate);
  EXPECT_THAT(error_of([&] { controller_.status(); }), HasSubstr("malformed reply `+        0,+ `"));
}

TEST_F(ShotControllerTest, ASilentControllerFailsEveryCallUntilItAnswersAgain) {
  sim_.inject_fault(ShotFault::kSilent, true);
  EXPECT_THAT(error_of([&] { controller_.name(); }), HasSubstr("`?:N` got no reply within 200 ms"));
  EXPECT_THAT(error_of([&] { controller_.move_relative(1, 5); }), HasSubstr("`M:1+P5` got no reply"));
  EXPECT_THAT(error_of([&] { controller_.status(); }), HasSubstr("`Q:` got no reply"));
  sim_.clear_faults();
  EXPECT_EQ(controller_.name(), "SHOT-302GS");
}

TEST(ShotControllerWallClock, WaitsUntilReadyAndTimesOutWhileBusy) {
  ShotSimulatorOptions o;
  o.speed = {1000, 20000, 100};
  ShotSimulator sim(o);
  ShotController controller(sim.device_path(), test_controller_options());
  const auto start = Clock::now();
  controller.move_relative(1, 2000);  // 100 ms at 20000 pulses/s
  EXPECT_TRUE(controller.busy());
  controller.wait_until_ready(2s, 10ms);
  EXPECT_GE(Clock::now() - start, 90ms);
  EXPECT_EQ(controller.status().positions_pulses, (Pulses{2000, 0}));

  controller.jog(2, shot::Direction::kPositive);
  EXPECT_THAT(error_of([&] { controller.wait_until_ready(100ms, 10ms); }), HasSubstr("still busy after 100 ms"));
  controller.emergency_stop();
  EXPECT_FALSE(controller.busy());
  EXPECT_GT(controller.status().positions_pulses[1], 1000);
}

TEST(ShotControllerPort, UnopenablePortsAndBadBaudRatesAreErrorsNamingThePort) {
  EXPECT_THAT(error_of([] { ShotController("/dev/loupe-no-such-port", test_controller_options()); }),
              HasSubstr("serial port /dev/loupe-no-such-port: cannot open"));
  ShotSimulator sim;
  ShotControllerOptions o = test_controller_options();
  o.serial.baud = 12345;
  EXPECT_THAT(error_of([&] { ShotController(sim.device_path(), o); }),
              HasSubstr("serial port " + sim.device_path() + ": unsupported baud rate 12345"));
  EXPECT_THAT(error_of([] { ShotController("/dev/null", test_controller_options()); }),
              HasSubstr("serial port /dev/null: not a terminal"));
  o.serial = {115200, false};
  EXPECT_EQ(ShotController(sim.device_path(), o).name(), "SHOT-302GS");
}

TEST(ShotSerialPort, FramesLinesAndTimesOut) {
  ShotSimulator sim;
  SerialPort port = SerialPort::open(sim.device_path());
  port.write_line("?:V", kReplyTimeout);
  EXPECT_EQ(port.read_line(kReplyTimeout), "V2.04");
  const auto start = Clock::now();
  EXPECT_EQ(port.read_line(50ms), std::nullopt);
  EXPECT_GE(Clock::now() - start, 50ms);
  EXPECT_LT(Clock::now() - start, 500ms);
}

// ShotAxis: the same controller seen in mm and rad.
TEST_F(ShotControllerTest, AxisMovesInMillimetresAndRadians) {
  auto controller = std::make_shared<ShotController>(sim_.device_path(), test_controller_options());
  ShotAxis x(controller, ShotAxisConfig::translation("stage_x", 1, 2.0));  // 2 pulses per um
  ShotAxis theta(controller, ShotAxisConfig::rotation("stage_theta", 2, 100.0));  // 100 pulses per degree
  EXPECT_EQ(x.name(), "stage_x");
  EXPECT_EQ(x.kind(), AxisKind::kTranslation);
  EXPECT_EQ(theta.kind(), AxisKind::kRotation);
  EXPECT_DOUBLE_EQ(x.config().pulses_per_unit, 2000.0);

  x.move_to(0.25);  // mm
  EXPECT_THAT(last_commands(sim_, 2), ElementsAre("A:1+P500", "G:"));
  theta.move_to(deg_to_rad(-3.0));
  EXPECT_THAT(last_commands(sim_, 2), ElementsAre("A:2-P300", "G:"));
  AxisStatus s = x.status();
  EXPECT_TRUE(s.moving);
  EXPECT_DOUBLE_EQ(s.target, 0.25);
  sim_.advance_time(1s);
  s = x.status();
  EXPECT_FALSE(s.moving);
  EXPECT_DOUBLE_EQ(s.position, 0.25);
  EXPECT_FALSE(s.at_limit);
  EXPECT_FALSE(s.fault);
  EXPECT_NEAR(theta.status().position, deg_to_rad(-3.0), 1e-12);

  x.stop();
  EXPECT_EQ(last_commands(sim_, 1)[0], "L:1");
  theta.emergency_stop();
  EXPECT_EQ(last_commands(sim_, 1)[0], "L:E");
}

TEST_F(ShotControllerTest, AxisErrorsNameTheAxisAndTheController) {
  auto controller = std::make_shared<ShotController>(sim_.device_path(), test_controller_options());
  ShotAxis x(controller, ShotAxisConfig::translation("stage_x", 1, 2.0));
  sim_.inject_fault(ShotFault::kAnswerNg);
  EXPECT_EQ(error_of([&] { x.move_to(1.0); }),
            "SHOT axis 'stage_x': SHOT controller on " + sim_.device_path() + ": `A:1+P2000` answered NG");
  EXPECT_TRUE(x.status().fault);  // ACK1 X
  sim_.inject_fault(ShotFault::kSilent);
  EXPECT_THAT(error_of([&] { x.status(); }), HasSubstr("SHOT axis 'stage_x': SHOT controller on"));
  EXPECT_THAT(error_of([&] { x.move_to(1e9); }), HasSubstr("beyond the controller's range"));
  EXPECT_THAT(error_of([&] { ShotAxis(controller, ShotAxisConfig::translation("bad", 3, 1.0)); }),
              HasSubstr("SHOT axis 'bad': channel 3 does not exist"));
  EXPECT_THAT(error_of([&] { ShotAxis(controller, ShotAxisConfig::rotation("zero", 1, 0.0)); }),
              HasSubstr("pulses per rad must be positive"));
}

TEST(ShotAxisTarget, StartsWhereTheControllerIsAndForgetsItsTargetOnAStop) {
  ShotSimulatorOptions o = manual_clock_options();
  o.initial_positions_pulses = {3000, 0};  // found at 1.5 mm (2 pulses per um)
  ShotSimulator sim(o);
  auto controller = std::make_shared<ShotController>(sim.device_path(), test_controller_options());
  ShotAxis x(controller, ShotAxisConfig::translation("stage_x", 1, 2.0));
  EXPECT_DOUBLE_EQ(x.status().target, 1.5);  // not 0: move_by(+1 um) must not mean "go to 0.001 mm"
  x.move_to(2.0);
  EXPECT_DOUBLE_EQ(x.status().target, 2.0);
  sim.advance_time(500ms);  // 500 of the 1000 pulses
  x.emergency_stop();
  EXPECT_DOUBLE_EQ(x.status().target, 1.75);  // where it stopped
}

// A channel that fronts another model's mechanics (the simulated world's drives, over which the
// hardware-in-the-loop bench runs): the simulator passes its moves and stops on and reports where
// the drive is.
// The simulator calls it on its server thread: every member is read and written under the lock.
class RecordingDrive : public ShotChannelDrive {
  template <typename F>
  auto with_lock(F f) const {
    std::lock_guard lock(mutex_);
    return f();
  }
  mutable std::mutex mutex_;

 public:
  void move_to(std::int64_t pulses) override { with_lock([&] { moves_.push_back(pulses), target_ = pulses; }); }
  void stop() override { with_lock([&] { stops_.push_back("stop"), target_ = position_; }); }
  void emergency_stop() override { with_lock([&] { stops_.push_back("emergency"), target_ = position_; }); }
  std::int64_t position() const override { return with_lock([&] { return position_; }); }
  bool moving() const override { return with_lock([&] { return target_ != position_; }); }
  bool at_limit() const override { return with_lock([&] { return limit_; }); }
  std::vector<std::int64_t> moves() const { return with_lock([&] { return moves_; }); }
  std::vector<std::string> stops() const { return with_lock([&] { return stops_; }); }
  void arrive_at(std::int64_t p) { with_lock([&] { position_ = p; }); }
  void set_limit(bool on) { with_lock([&] { limit_ = on; }); }

 private:
  std::vector<std::int64_t> moves_;
  std::vector<std::string> stops_;
  std::int64_t position_ = 40, target_ = 40;
  bool limit_ = false;
};

TEST(ShotChannelDrives, MovesStopsAndStatusGoThroughTheDrive) {
  auto drive = std::make_shared<RecordingDrive>();
  ShotSimulatorOptions o = manual_clock_options();
  o.drives[1] = drive;  // channel 2; channel 1 keeps the simulator's own motion
  ShotSimulator sim(o);
  ShotController controller(sim.device_path(), test_controller_options());
  EXPECT_EQ(controller.status().positions_pulses, (Pulses{0, 40}));
  controller.move_absolute(2, 1000);
  EXPECT_THAT(drive->moves(), ElementsAre(1000));
  EXPECT_TRUE(controller.busy());
  sim.advance_time(10s);  // the simulator's clock does not move a channel with a drive
  EXPECT_EQ(controller.status().positions_pulses, (Pulses{0, 40}));
  drive->arrive_at(1000);
  EXPECT_FALSE(controller.busy());
  EXPECT_EQ(controller.status().positions_pulses, (Pulses{0, 1000}));
  controller.move_relative(2, -250);
  EXPECT_THAT(drive->moves(), ElementsAre(1000, 750));
  controller.stop(shot::Channel::kAxis2);
  controller.emergency_stop();
  EXPECT_THAT(drive->stops(), ElementsAre("stop", "emergency"));
  drive->set_limit(true);
  EXPECT_EQ(controller.status().limits, shot::Limits::kAxis2);
  // Homing drives the channel to the mechanical origin; the logical origin follows on arrival.
  controller.set_logical_origin(shot::Channel::kAxis2);
  EXPECT_EQ(controller.status().positions_pulses[1], 0);
  controller.home(shot::Channel::kAxis2);
  EXPECT_EQ(drive->moves().back(), 0);
  drive->arrive_at(0);
  EXPECT_EQ(controller.status().positions_pulses[1], 0);
}

TEST(ShotLineCut, EveryLaterCallFailsNamingThePortAndAMoveUnderWayRunsOn) {
  ShotSimulator sim(manual_clock_options());
  ShotController controller(sim.device_path(), test_controller_options());
  controller.move_relative(1, 1000);
  sim.disconnect();
  EXPECT_THAT(error_of([&] { controller.status(); }), HasSubstr("SHOT controller on " + sim.device_path()));
  EXPECT_THAT(error_of([&] { controller.emergency_stop(); }), HasSubstr("`L:E`"));
  sim.advance_time(2s);
  EXPECT_EQ(sim.positions_pulses(), (Pulses{1000, 0}));  // nobody could stop it
}

TEST(ShotLineCut, ALineCutAsAMoveStartsFailsTheGoAndTheMoveRunsOn) {
  ShotSimulator sim(manual_clock_options());
  ShotController controller(sim.device_path(), test_controller_options());
  sim.inject_fault(ShotFault::kHangUp, false, "G:");
  // The G: is carried out, and its reply lost with the line.
  EXPECT_THAT(error_of([&] { controller.move_relative(2, -400); }),
              HasSubstr("SHOT controller on " + sim.device_path() + ": `G:` (after `M:2-P400`)"));
  EXPECT_TRUE(sim.busy());
  EXPECT_THAT(error_of([&] { controller.emergency_stop(); }), HasSubstr("`L:E`"));
  sim.advance_time(1s);
  EXPECT_EQ(sim.positions_pulses(), (Pulses{0, -400}));
}

}  // namespace
}  // namespace loupe::hw
