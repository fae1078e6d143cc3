// Paper 000's alignment on the simulated bench, against the world's truth: a whole run (paused
// and resumed on the way), the two injected faults (a lost frame, a stalled stage) stopping it in
// a safe state with the reason in the session log, and the refusal without a calibration. One
// Jacobian calibration serves every test (the benches are built from the same seed).
#include "assembly/align000_procedure.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>

#include "assembly/align000_trial.h"
#include "assembly/session_replay.h"
#include "hw/simulated_bench.h"
#include "render/egl_context.h"
#include "assembly/test_folders.h"

namespace loupe::assembly {
namespace {

constexpr std::uint64_t kSeed = 3;

using testing::source_dir;

class Align000OnTheBench : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    context_ = EglContext::create();
    base_ = std::make_unique<hw::BenchConfig>(hw::load_bench_config(source_dir() / "assets/benches/paper000.json"));
    Align000Trial trial(*base_, kSeed, Align000TrialOptions{}, context_.get());
    Align000Outcome outcome;
    ASSERT_TRUE(trial.calibrate(outcome)) << outcome.reason;
    calibration_ = std::make_unique<Align000Calibration>(Align000Calibration::from_run(*trial.calibration()));
    ASSERT_TRUE(calibration_->missing().empty());
  }
  static void TearDownTestSuite() {
    calibration_.reset();
    base_.reset();
    context_.reset();
  }
  void SetUp() override {
    ASSERT_TRUE(calibration_);
    config_ = align000_trial_bench(*base_, kSeed, Align000TrialOptions{});
    bench_ = std::make_unique<hw::SimulatedBench>(config_, context_.get());
    imager_ = std::make_unique<ExpectedImager>(*context_, config_);
    folder_ = std::filesystem::temp_directory_path() /
              ("loupe_align000_gl_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(folder_);
  }
  void TearDown() override { std::filesystem::remove_all(folder_); }

  // Steps until the procedure enters `stage` (or finishes); true if it got there.
  static bool run_until(Align000Procedure& p, const std::string& stage, int max_steps = 60) {
    for (int k = 0; k < max_steps && !is_finished(p.state()); ++k) {
      if (p.stage() == stage) return true;
      p.step();
    }
    return p.stage() == stage;
  }
  bool stopped_safely() const {
    for (const auto& axis : bench_->motion().axis_names()) {
      if (bench_->motion().status(axis).moving) return false;
    }
    return true;
  }
  static std::string fault_text(const SessionLog& log) {
    std::string text;
    for (const auto* r : log.of_kind(record_kind::kFault, "align000")) text += r->payload.dump();
    return text;
  }

  static inline std::unique_ptr<EglContext> context_;
  static inline std::unique_ptr<hw::BenchConfig> base_;
  static inline std::unique_ptr<Align000Calibration> calibration_;
  hw::BenchConfig config_;
  std::unique_ptr<hw::SimulatedBench> bench_;
  std::unique_ptr<ExpectedImager> imager_;  // as the trials give the procedure (expected_image.h)
  std::filesystem::path folder_;
};

TEST_F(Align000OnTheBench, AlignsAndInsertsWithinThePapersErrorsPausedAndResumedOnTheWay) {
  const AlignmentError before = alignment_error(bench_->world().true_scene());
  {
    Session session(folder_);
    session.set_bench_clock([this] { return bench_->world().clock().now_s(); });
    Align000Procedure p(*bench_, config_, *calibration_, &session, Align000Options::fast());
    p.set_expected_image(imager_->function());
    ASSERT_TRUE(run_until(p, "coarse orientation")) << p.reason();
    // Paused: steps do nothing, the bench's clock stands still.
    p.pause();
    const int steps = p.steps();
    const double t = bench_->world().clock().now_s();
    p.step();
    p.step();
    EXPECT_EQ(p.state(), ProcedureState::kPaused);
    EXPECT_EQ(p.steps(), steps);
    EXPECT_EQ(bench_->world().clock().now_s(), t);
    p.resume();
    for (int k = 0; k < 80 && !is_finished(p.state()); ++k) p.step();
    std::cout << "[ align000 ] insertion cycles " << p.counts().insertion << ", stage " << p.stage() << ": " << p.reason() << "\n";
    ASSERT_TRUE(p.final_truth()) << p.stage() << ": " << p.reason();
    const AlignmentError& e = *p.final_truth();
    std::cout << "[ align000 ] before: " << before.orientation_error_deg() << " deg, " << before.position_error_um()
              << " um; after: " << e.orientation_error_deg() << " deg (" << rad_to_deg(e.rotation_rad.x()) << ", "
              << rad_to_deg(e.rotation_rad.y()) << ", " << rad_to_deg(e.rotation_rad.z()) << "), "
              << e.position_error_um() << " um; control steps " << p.counts().control_steps << " (coarse "
              << p.counts().coarse << ", fine " << p.counts().fine << ", position " << p.counts().position << ")\n";
    ASSERT_EQ(p.state(), ProcedureState::kSucceeded) << p.stage() << ": " << p.reason();
    // The paper's own accuracy (0.1 deg, 2 um) against the truth; the trials measure the tighter
    // targets of issue 6.
    EXPECT_LT(e.orientation_error_deg(), 0.1);
    EXPECT_LT(e.position_error_um(), 2.0);
    EXPECT_GT(before.orientation_error_deg(), 0.5);
    // Inserted about 10 % of B's 30 mm without a contact.
    const AlignmentError after = *p.truth_now();
    EXPECT_LT(after.gap_mm, -2.5);
    EXPECT_FALSE(bench_->world().contact());
    EXPECT_EQ(p.snapshots().size(), 9u);
  }
  const SessionLog log = read_session(folder_);
  std::set<std::string> stages;
  for (const auto* r : log.of_kind(record_kind::kStage, "align000")) stages.insert(r->context.stage);
  for (const char* s : {"measure B", "move B out of view", "refocus C1 on A", "measure A", "coarse orientation",
                        "fine orientation", "A's feature lines", "position", "insert"}) {
    EXPECT_TRUE(stages.count(s)) << "no stage record for " << s;
  }
  const auto estimates = log.of_kind(record_kind::kEstimate, "align000");
  ASSERT_FALSE(estimates.empty());
  for (const auto* r : estimates) EXPECT_TRUE(r->truth.has_value());
  EXPECT_FALSE(log.of_kind(record_kind::kCommand, "align000").empty());
  EXPECT_EQ(log.of_kind(record_kind::kResult, "align000").size(), 1u);
}

TEST_F(Align000OnTheBench, ALostFrameStopsItSafelyWithTheReasonInTheLog) {
  {
    Session session(folder_);
    Align000Procedure p(*bench_, config_, *calibration_, &session, Align000Options::fast());
    ASSERT_TRUE(run_until(p, "coarse orientation")) << p.reason();
    bench_->faults().drop_frames("C2", 1);
    for (int k = 0; k < 5 && !is_finished(p.state()); ++k) p.step();
    ASSERT_EQ(p.state(), ProcedureState::kFailed);
    EXPECT_NE(p.reason().find("frame lost"), std::string::npos) << p.reason();
    EXPECT_TRUE(stopped_safely());
  }
  const SessionLog log = read_session(folder_);
  EXPECT_NE(fault_text(log).find("frame lost"), std::string::npos);
}

TEST_F(Align000OnTheBench, AStalledStageStopsItSafelyWithTheReasonInTheLog) {
  {
    Session session(folder_);
    Align000Procedure p(*bench_, config_, *calibration_, &session, Align000Options::fast());
    p.step();  // measure B
    ASSERT_EQ(p.stage(), "measure B");
    bench_->faults().stall_axis("mx");
    p.step();  // the focus drive's image shift (f1 moves, not mx)
    ASSERT_EQ(p.stage(), "focus drive's image shift") << p.reason();
    p.step();  // move B out of view: mx does not get there
    ASSERT_EQ(p.state(), ProcedureState::kFailed);
    EXPECT_EQ(p.stage(), "move B out of view");
    EXPECT_NE(p.reason().find("'mx' did not reach its target"), std::string::npos) << p.reason();
    EXPECT_NE(p.reason().find("stalled"), std::string::npos) << p.reason();
    EXPECT_TRUE(stopped_safely());
  }
  const SessionLog log = read_session(folder_);
  EXPECT_NE(fault_text(log).find("did not reach its target"), std::string::npos);
}

TEST_F(Align000OnTheBench, RefusesToStartWithoutTheCalibration) {
  Align000Calibration none;
  Align000Procedure p(*bench_, config_, none, nullptr);
  EXPECT_EQ(p.step(), ProcedureState::kFailed);
  EXPECT_NE(p.reason().find("refusing to start"), std::string::npos);
  EXPECT_NE(p.reason().find("J1, J2, J3, V2', V3'"), std::string::npos) << p.reason();
  EXPECT_EQ(bench_->world().clock().now_s(), 0.0);
}

// A bench as made where fine orientation found lever 2's P and lever 3's Q in A's region R at
// once and stopped (trial 4 of `loupe trials --seed 7`): C1 finds the levers' side edges outside
// each, 2.0-3.7 px too wide in all, inside the grooves' 4.3 px of clearance. With the corners at
// the levers' width it aligns and inserts (1.85 um, 0.043 deg here), as a trial does.
TEST(Align000OnABenchAsMade, TheBenchWhoseCornersFellIntoRBothWaysAlignsAndInserts) {
  auto context = EglContext::create();
  const hw::BenchConfig base = hw::load_bench_config(source_dir() / "assets/benches/paper000.json");
  Align000Trial trial(base, 6447931814288417549ull, Align000TrialOptions{}, context.get());
  const Align000Outcome outcome = trial.run();
  ASSERT_TRUE(outcome.success) << outcome.stage << ": " << outcome.reason;
  ASSERT_TRUE(outcome.final_error);
  std::cout << "[ align000 ] " << outcome.final_error->orientation_error_deg() << " deg, "
            << outcome.final_error->position_error_um() << " um, control steps " << outcome.counts.control_steps << "\n";
  EXPECT_GE(outcome.counts.fine, 1);
  EXPECT_LT(outcome.final_error->orientation_error_deg(), 0.05);  // issue 15's target
  EXPECT_LT(outcome.final_error->position_error_um(), 2.0);       // paper 000's accuracy
  EXPECT_LE(outcome.counts.control_steps, 12);                    // issue 15's target
  ASSERT_TRUE(outcome.after_insertion);
  EXPECT_LT(outcome.after_insertion->gap_mm, -2.5);
  EXPECT_FALSE(trial.bench().world().contact());
}

}  // namespace
}  // namespace loupe::assembly
