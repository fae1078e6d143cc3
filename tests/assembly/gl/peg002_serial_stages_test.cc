// Hardware in the loop: paper 002's peg-in-hole with every stage over loupe's real SHOT serial
// driver, to simulated SHOT controllers on pseudo-terminals that move the simulated world's
// drives (`loupe run --serial-stages`). It inserts as on the simulated bench; and a controller
// that answers NG, garbage or nothing, or whose line is cut as a move starts, fails the procedure
// with the port in the reason, every other stage stopped, and the session readable to its end.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "assembly/peg002_procedure.h"
#include "assembly/peg002_trial.h"
#include "assembly/report_data.h"
#include "assembly/session_replay.h"
#include "assembly/test_folders.h"
#include "hw/simulated_bench.h"
#include "render/egl_context.h"

namespace loupe::assembly {
namespace {

using ::testing::HasSubstr;
using testing::source_dir;

constexpr std::uint64_t kSeed = 2;

class Peg002OverSerialStages : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    context_ = EglContext::create();
    base_ = std::make_unique<hw::BenchConfig>(hw::load_bench_config(source_dir() / "assets/benches/paper002.json"));
    base_->serial_stages = true;
  }
  static void TearDownTestSuite() {
    base_.reset();
    context_.reset();
  }
  static std::string text_of(const SessionLog& log, const std::string& kind) {
    std::string text;
    for (const auto* r : log.of_kind(kind, "peg002")) text += r->payload.dump();
    return text;
  }
  static inline std::unique_ptr<EglContext> context_;
  static inline std::unique_ptr<hw::BenchConfig> base_;
};

TEST_F(Peg002OverSerialStages, InsertsAsOnTheSimulatedBench) {
  Peg002TrialOptions options;
  options.calibration_target_model = source_dir() / "assets/models/chessboard.glb";
  Peg002Trial trial(*base_, kSeed, options, context_.get());
  hw::SerialStages* serial = trial.bench().serial_stages();
  ASSERT_NE(serial, nullptr);
  const Peg002Outcome o = trial.run();
  ASSERT_TRUE(o.success) << o.reason;
  ASSERT_TRUE(o.at_insertion && o.after);
  EXPECT_LT(1000 * o.at_insertion->lateral_mm(), 10.0);  // within the radial clearance
  EXPECT_NEAR(o.after->depth_mm(), options.procedure.insertion_depth_mm, 0.05);
  // The carrier and the jaws really went over the line: absolute moves, then G:, and status.
  for (const char* axis : {"cx", "cy", "cz", "jaws", "az"}) {
    const auto commands = serial->controller(axis).received_commands();
    EXPECT_GT(std::count_if(commands.begin(), commands.end(), [](const std::string& c) { return c == "G:"; }), 0) << axis;
    EXPECT_GT(std::count_if(commands.begin(), commands.end(), [](const std::string& c) { return c == "Q:"; }), 10) << axis;
  }
}

struct ControllerFault {
  const char* name;
  hw::ShotFault fault;
  bool always;
  const char* prefix;
  const char* reason;  // in the procedure's reason
  bool jaws_stopped;   // whether loupe could stop the jaws (their controller still listens)
  friend void PrintTo(const ControllerFault& c, std::ostream* os) { *os << c.name; }
};

class Peg002SerialFault : public Peg002OverSerialStages, public ::testing::WithParamInterface<ControllerFault> {};

// The jaws' controller fails as the procedure starts: its first move opens them (0.08 to 0.2 mm,
// 0.6 s), while a focus drive on another controller is on its way.
TEST_P(Peg002SerialFault, FailsNamingThePortStopsTheOthersAndKeepsTheSession) {
  const ControllerFault& c = GetParam();
  const std::filesystem::path folder = testing::fresh_dir(std::string("serial_fault_") + c.name);
  std::string port;
  {
    Session session(folder);
    Peg002Trial trial(*base_, kSeed, {}, context_.get());
    hw::SerialStages& serial = *trial.bench().serial_stages();
    port = serial.port("jaws");
    Peg002Calibration calibration;  // no Zhang here: the fault strikes long before CCD-3 is used
    calibration.intrinsics = trial.bench().world().true_camera("CCD-3").pinhole();
    Peg002Procedure p(trial.bench(), trial.config(), calibration, &session);
    trial.bench().motion().move_by("fc1", 0.5);
    serial.controller("jaws").inject_fault(c.fault, c.always, c.prefix);
    p.step();  // grip: open the jaws
    ASSERT_EQ(p.state(), ProcedureState::kFailed);
    EXPECT_EQ(p.stage(), "grip (eye-to-hand CCD-1, CCD-2)");
    EXPECT_THAT(p.reason(), HasSubstr("SHOT controller on " + port)) << p.reason();
    EXPECT_THAT(p.reason(), HasSubstr(c.reason)) << p.reason();
    // Every other controller stopped its axes; the faulty one did when it still listened.
    for (const auto& [other, axes] : serial.ports()) {
      if (other != port) {
        EXPECT_FALSE(serial.controller(axes.front()).busy()) << other;
      }
    }
    EXPECT_LT(serial.controller("fc1").positions_pulses()[0], 500);
    // The jaws (0.5 um a pulse) stopped where they were, at 0.08 mm, or, with the line cut, run
    // on towards the opening they were sent to: nothing on this side of the cable stops them.
    EXPECT_EQ(serial.controller("jaws").busy(), !c.jaws_stopped);
    if (c.jaws_stopped) {
      EXPECT_EQ(serial.controller("jaws").positions_pulses()[0], 160);
    }
    session.close();
  }
  // The session reads to its last record, which says why, and a report can be made from it.
  const SessionLog log = read_session(folder);
  EXPECT_THAT(text_of(log, record_kind::kFault), HasSubstr(port));
  EXPECT_THAT(text_of(log, record_kind::kCommand), HasSubstr("stop all axes"));
  const RunReport report = run_report_from_session(log, "peg002", false, "injected", "serial fault");
  write_run_report(folder / "report", report);
  EXPECT_TRUE(std::filesystem::exists(folder / "report" / "report.html"));
}

INSTANTIATE_TEST_SUITE_P(
    EveryFault, Peg002SerialFault,
    ::testing::Values(ControllerFault{"ng", hw::ShotFault::kAnswerNg, true, "", "answered NG", true},
                      ControllerFault{"garbage", hw::ShotFault::kGarble, true, "", "got a", true},
                      ControllerFault{"silence", hw::ShotFault::kSilent, true, "", "got no reply within 1000 ms", true},
                      ControllerFault{"garbled_go", hw::ShotFault::kGarble, false, "G:", "instead of OK", true},
                      ControllerFault{"line_cut_at_go", hw::ShotFault::kHangUp, false, "G:", "`G:`", false}),
    [](const ::testing::TestParamInfo<ControllerFault>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace loupe::assembly
