// Paper 002's peg-in-hole procedure end to end on the simulated paper-002 bench, measured against
// the world's truth; a stalled axis and a lost frame stop it safely with the reason in the log;
// bad input is refused.
#include "assembly/peg002_procedure.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "assembly/peg002_trial.h"
#include "assembly/session_replay.h"
#include "hw/simulated_bench.h"
#include "render/egl_context.h"
#include "assembly/test_folders.h"

namespace loupe::assembly {
namespace {

constexpr std::uint64_t kSeed = 2;

using testing::source_dir;

Peg002TrialOptions trial_options() {
  Peg002TrialOptions o;
  o.calibration_target_model = source_dir() / "assets/models/chessboard.glb";
  return o;
}

class Peg002OnTheBench : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    context_ = EglContext::create();
    base_ = std::make_unique<hw::BenchConfig>(hw::load_bench_config(source_dir() / "assets/benches/paper002.json"));
  }
  static void TearDownTestSuite() {
    base_.reset();
    context_.reset();
  }
  void SetUp() override {
    folder_ = std::filesystem::temp_directory_path() /
              ("loupe_peg002_gl_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(folder_);
  }
  void TearDown() override {
    if (!std::getenv("LOUPE_KEEP_TEST_OUTPUT")) std::filesystem::remove_all(folder_);
  }
  static bool stopped_safely(hw::SimulatedBench& bench) {
    for (const auto& axis : bench.motion().axis_names()) {
      if (bench.motion().status(axis).moving && bench.faults().to_json()["stalled_axes"].dump().find(axis) == std::string::npos) return false;
    }
    return true;
  }
  static std::string text_of(const SessionLog& log, const std::string& kind) {
    std::string text;
    for (const auto* r : log.of_kind(kind, "peg002")) text += r->payload.dump();
    return text;
  }
  static void print(const Peg002Outcome& o) {
    std::printf("[peg002] seed %llu at %.1f um/px: %s (%s) registration error %.3f px, e_av %.3f px, lateral error at "
                "insertion %.2f um (truth), predicted %.2f um, tip depth after %.1f um, steps X %d Z %d\n",
                static_cast<unsigned long long>(o.seed), o.um_per_px, o.success ? "inserted" : "FAILED", o.reason.c_str(),
                o.registration_error_px.value_or(-1), o.e_av_px.value_or(-1),
                o.at_insertion ? 1000 * o.at_insertion->lateral_mm() : -1.0, o.predicted_lateral_um.value_or(-1),
                o.after ? 1000 * o.after->depth_mm() : -1.0, o.counts.align_x, o.counts.align_z);
  }

  static inline std::unique_ptr<EglContext> context_;
  static inline std::unique_ptr<hw::BenchConfig> base_;
  std::filesystem::path folder_;
};

TEST_F(Peg002OnTheBench, InsertsThePegAt3UmPerPixelAgainstTheTruth) {
  Peg002TrialOptions options = trial_options();
  options.um_per_px = 3.0;
  Peg002Outcome o;
  {
    Session session(folder_);
    Peg002Trial trial(*base_, kSeed, options, context_.get(), &session);
    session.set_bench_clock([&trial] { return trial.bench().world().clock().now_s(); });
    o = trial.run();
    session.set_bench_clock(nullptr);
    print(o);
    ASSERT_TRUE(o.success) << o.reason;
    // The truth: the peg's tip was within the radial clearance (10 um) of the hole axis when the
    // insertion started, and it ended inside the hole, as deep as asked, without a contact.
    ASSERT_TRUE(o.at_insertion && o.after && o.initial);
    EXPECT_GT(1000 * o.initial->lateral_mm(), 100.0);  // it started far off (0.9 mm in X)
    EXPECT_LT(1000 * o.at_insertion->lateral_mm(), 10.0);
    EXPECT_NEAR(o.after->depth_mm(), options.procedure.insertion_depth_mm, 0.05);
    EXPECT_FALSE(trial.bench().motion().fault());
    ASSERT_TRUE(o.registration_error_px);
    EXPECT_LT(*o.registration_error_px, 3.0);  // paper 002: about 3 px
    ASSERT_TRUE(o.predicted_lateral_um);
    EXPECT_LE(*o.predicted_lateral_um, 10.0);
    EXPECT_GE(o.counts.calibration_pairs, 4);
    // CCD-3's intrinsics came from chessboard views imaged on the bench (the holder took the board
    // away afterwards), solved as the wizard's advice says, against the true camera.
    EXPECT_FALSE(trial.bench().world().world_from_target().has_value());
    ASSERT_TRUE(o.intrinsics_fx_error_pct && o.intrinsics_principal_point_error_px);
    EXPECT_LT(std::abs(*o.intrinsics_fx_error_pct), 1.0);
    EXPECT_LT(*o.intrinsics_principal_point_error_px, 40.0);  // what shallow-DoF views pin down least
  }
  const SessionLog log = read_session(folder_);
  const std::string stages = text_of(log, record_kind::kStage);
  for (const char* s : {"grip", "transport", "intrinsics", "virtual calibration", "align X", "align Z", "to the hole's entrance",
                        "align Z in the side camera (CCD-2)", "go/no-go", "insert"}) {
    EXPECT_NE(stages.find(s), std::string::npos) << s;
  }
  // Z aligned again at the entrance in CCD-2 from the rod's silhouettes and the peg's profile;
  // each of those estimates carries the truth. On 100 benches the last one was within -4.5 to
  // +2.2 um of it (docs/procedure-peg002.md).
  int side = 0;
  for (const auto* r : log.of_kind(record_kind::kEstimate, "peg002")) {
    if (r->payload.value("what", "") != "Z in the side camera (CCD-2)") continue;
    ++side;
    ASSERT_TRUE(r->truth);
    const double est = r->payload["errors"]["dz_um"].get<double>(), truth = (*r->truth)["errors"]["dz_um"].get<double>();
    std::printf("[peg002] side camera: hole - tip along Z %.2f um, truth %.2f um\n", est, truth);
    EXPECT_NEAR(est, truth, 5.0);
  }
  EXPECT_GE(side, 1);
  EXPECT_EQ(side, o.counts.side_z);
  EXPECT_EQ(log.of_kind(record_kind::kResult, "peg002").size(), 1u);
  // Every estimate of phase 3 carries the truth beside it.
  int with_truth = 0;
  for (const auto* r : log.of_kind(record_kind::kEstimate, "peg002")) with_truth += r->truth ? 1 : 0;
  EXPECT_GE(with_truth, 4);
}

// A bench that failed before (`loupe trials --procedure peg002 --seed 3`'s trial 7): its CCD-2
// points 30 px off, and about the tip's own prediction the peg's end search took the jaws' front,
// 65 px behind the tip, for it; the side camera's Z read 19 um off and its servo hunted until
// the cycle budget ran out. Issue 15's targets on it: inserted, lateral error <= 5 um, the
// go/no-go's prediction covering the truth.
TEST_F(Peg002OnTheBench, InsertsOnABenchWhoseSideCameraPointsOffAsFarAsTheJawsFromTheTip) {
  Peg002TrialOptions options = trial_options();
  options.um_per_px = 3.0;
  Peg002Trial trial(*base_, 17258234284647617718ull, options, context_.get(), nullptr);
  const Peg002Outcome o = trial.run();
  print(o);
  ASSERT_TRUE(o.success) << o.reason;
  ASSERT_TRUE(o.at_insertion && o.predicted_lateral_um && o.side_z_error_um);
  EXPECT_LT(1000 * o.at_insertion->lateral_mm(), 5.0);
  EXPECT_GE(*o.predicted_lateral_um, 1000 * o.at_insertion->lateral_mm());
  EXPECT_LT(std::abs(*o.side_z_error_um), 5.0);
  EXPECT_LE(o.counts.side_z, 4);  // converged, not hunting
}

// CCD-3's pose prior is the mounting tolerance the bench file declares, also when the bench was
// made worse than that (`loupe trials --deviation-scale 3`).
TEST_F(Peg002OnTheBench, TakesCcd3sPosePriorFromTheBenchFilesDeclaredTolerance) {
  hw::BenchConfig base = *base_;
  base.truth.camera_rotation_deg = 0.2;
  base.truth.camera_position_mm = 0.03;
  base.truth.deviation_scale = 3.0;
  Peg002Trial trial(base, kSeed, trial_options(), context_.get(), nullptr);
  EXPECT_DOUBLE_EQ(trial.options().procedure.camera_rotation_sigma_deg, 0.2);
  EXPECT_DOUBLE_EQ(trial.options().procedure.camera_position_sigma_mm, 0.03);
  // The bench itself departs by three times what the same seed makes at the declared tolerance.
  hw::BenchConfig declared = base;
  declared.truth.deviation_scale = 1.0;
  Peg002Trial as_declared(declared, kSeed, trial_options(), context_.get(), nullptr);
  auto turned = [](Peg002Trial& t) {
    const Camera nominal = t.config().nominal.camera("CCD-3"), made = t.bench().world().true_camera("CCD-3");
    return Eigen::AngleAxisd((made.cam_from_world * nominal.cam_from_world.inverse()).linear()).angle();
  };
  EXPECT_GT(turned(as_declared), 0.0);
  EXPECT_NEAR(turned(trial), 3.0 * turned(as_declared), 1e-9);
}

TEST_F(Peg002OnTheBench, PausesAndStepsAndAStalledAxisStopsItWithTheReason) {
  Peg002TrialOptions options = trial_options();
  {
    Session session(folder_);
    Peg002Trial trial(*base_, kSeed, options, context_.get());
    Peg002Procedure p(trial.bench(), trial.config(), trial.calibration(), &session, options.procedure);
    p.step();  // grip
    ASSERT_EQ(p.state(), ProcedureState::kRunning) << p.reason();
    p.pause();
    const double t = trial.bench().world().clock().now_s();
    p.step();  // paused: nothing happens
    EXPECT_EQ(p.steps(), 1);
    EXPECT_EQ(trial.bench().world().clock().now_s(), t);
    p.resume();
    for (int k = 0; k < 30 && p.stage() != "align Z" && !is_finished(p.state()); ++k) p.step();
    std::cout << "[ peg002 ] align Z reached after " << p.steps() << " steps\n";
    ASSERT_EQ(p.stage(), "align Z") << p.reason();
    // The carrier's Y axis jams: the tip does not get to the hole's entrance (the first move
    // along Y after the alignment), and the peg never enters.
    trial.bench().faults().stall_axis("cy");
    for (int k = 0; k < 25 && !is_finished(p.state()); ++k) p.step();
    ASSERT_EQ(p.state(), ProcedureState::kFailed);
    EXPECT_EQ(p.stage(), "to the hole's entrance");
    EXPECT_NE(p.reason().find("'cy' did not reach its target"), std::string::npos) << p.reason();
    EXPECT_TRUE(stopped_safely(trial.bench()));
  }
  const SessionLog log = read_session(folder_);
  EXPECT_NE(text_of(log, record_kind::kFault).find("did not reach its target"), std::string::npos);
  EXPECT_NE(text_of(log, record_kind::kCommand).find("stop all axes"), std::string::npos);
}

TEST_F(Peg002OnTheBench, ALostFrameOfTheEyeInHandCameraStopsIt) {
  Peg002TrialOptions options = trial_options();
  {
    Session session(folder_);
    Peg002Trial trial(*base_, kSeed, options, context_.get());
    Peg002Procedure p(trial.bench(), trial.config(), trial.calibration(), &session, options.procedure);
    trial.bench().faults().drop_frames("CCD-3", 1);
    for (int k = 0; k < 10 && !is_finished(p.state()); ++k) p.step();
    ASSERT_EQ(p.state(), ProcedureState::kFailed);
    EXPECT_NE(p.reason().find("frame lost"), std::string::npos) << p.reason();
    EXPECT_EQ(p.stage(), "virtual calibration (step-wise, eqs 9-12)");
    EXPECT_TRUE(stopped_safely(trial.bench()));
  }
  const SessionLog log = read_session(folder_);
  EXPECT_NE(text_of(log, record_kind::kFault).find("frame lost"), std::string::npos);
}

TEST_F(Peg002OnTheBench, RefusesToStartWithoutIntrinsics) {
  Peg002Trial trial(*base_, kSeed, {}, context_.get());
  const double jaws = trial.bench().motion().status("jaws").position;
  const double t = trial.bench().world().clock().now_s();
  Peg002Procedure p(trial.bench(), trial.config(), Peg002Calibration{}, nullptr);
  EXPECT_EQ(p.step(), ProcedureState::kFailed);
  EXPECT_NE(p.reason().find("lacks CCD-3 intrinsics"), std::string::npos) << p.reason();
  EXPECT_EQ(trial.bench().motion().status("jaws").position, jaws);  // nothing moved
  EXPECT_EQ(trial.bench().world().clock().now_s(), t);
}

TEST_F(Peg002OnTheBench, RefusesBadOptionsAndBenches) {
  hw::SimulatedBench bench(*base_, context_.get());
  auto refused = [&](const hw::BenchConfig& config, const Peg002Options& o, const std::string& what) {
    try {
      Peg002Procedure p(bench, config, Peg002Calibration{}, nullptr, o);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  Peg002Options o;
  o.align_tolerance_mm = -1;
  refused(*base_, o, "align_tolerance_mm");
  o = {};
  o.hole_diameter_mm = 0.07;
  refused(*base_, o, "hole_diameter_mm");
  o = {};
  o.side_frames = 0;
  refused(*base_, o, "side_frames");
  o = {};
  o.rod_diameter_mm = 0.05;
  refused(*base_, o, "rod_diameter_mm");
  o = {};
  o.approach_mm["az"] = 0.0;
  refused(*base_, o, "not an axis of the carrier");
  o = {};
  o.ccd3 = "CCD-9";
  refused(*base_, o, "CCD-9");
  hw::BenchConfig no_carrier = *base_;
  std::erase_if(no_carrier.stages, [](const hw::StageConfig& s) { return s.role == hw::StageRole::kCarrier; });
  refused(no_carrier, {}, "no carrier");

  Peg002TrialOptions t;
  t.um_per_px = 2.0;
  EXPECT_THROW(t.check(), Error);
  t.um_per_px = 5.0;
  EXPECT_NO_THROW(t.check());
  // Without the chessboard the trial's operator has nothing to show CCD-3: its run says so.
  Peg002Trial no_board(*base_, kSeed, t, context_.get());
  const Peg002Outcome without = no_board.run();
  EXPECT_FALSE(without.success);
  EXPECT_NE(without.reason.find("no calibration target model"), std::string::npos) << without.reason;
}

}  // namespace
}  // namespace loupe::assembly
