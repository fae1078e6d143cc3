// The state machine of paper 000's alignment without rendering: a fake bench whose stages are the
// simulated world's (no GL needed for them) and whose cameras are fakes (blank frames, or frames
// that are lost). What it checks: the refusal without a calibration, the safe stop (every axis
// stopped, the reason in the session log) on missing features and on a lost frame, pausing, the
// calibration adapter and the options. The whole procedure on rendered images is in
// tests/assembly/gl/align000_procedure_test.cc.
#include "assembly/align000_procedure.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "assembly/alignment_truth.h"
#include "assembly/session_replay.h"
#include "calib/calibration_set.h"
#include "core/error.h"
#include "hw/simulated_bench.h"
#include "hw/simulated_world.h"
#include "assembly/test_folders.h"

namespace loupe::assembly {
namespace {

using testing::source_dir;

class FakeCamera : public hw::CameraDevice {
 public:
  explicit FakeCamera(std::string name) : name_(std::move(name)) {}
  std::string name() const override { return name_; }
  hw::Frame grab() override {
    ++grabs;
    if (lose_frames > 0) {
      --lose_frames;
      throw Error("camera '" + name_ + "': frame lost");
    }
    hw::Frame f;
    f.image = cv::Mat(2050, 2448, CV_8UC1, cv::Scalar(20));
    return f;
  }
  hw::PixelFormat pixel_format() const override { return hw::PixelFormat::kMono8; }
  cv::Size sensor_size() const override { return {2448, 2050}; }
  void set_exposure_us(double) override {}
  double exposure_us() const override { return 1000; }
  void set_gain_db(double) override {}
  double gain_db() const override { return 0; }
  void set_roi(const cv::Rect&) override {}
  cv::Rect roi() const override { return {}; }
  void set_frame_rate_hz(double) override {}
  double frame_rate_hz() const override { return 10; }
  int grabs = 0;
  int lose_frames = 0;

 private:
  std::string name_;
};

// The simulated world's stages and clock, fake cameras.
class FakeBench : public hw::Bench {
 public:
  explicit FakeBench(const hw::BenchConfig& config) : world_(config), stages_(hw::stage_groups(config)) {
    for (const char* c : {"C1", "C2", "C3"}) cameras_[c] = std::make_unique<FakeCamera>(c);
  }
  std::string name() const override { return "fake"; }
  bool simulated() const override { return false; }
  std::vector<std::string> camera_names() const override { return {"C1", "C2", "C3"}; }
  hw::CameraDevice& camera(const std::string& name) override {
    auto it = cameras_.find(name);
    if (it == cameras_.end()) no_such_camera(name);
    return *it->second;
  }
  FakeCamera& fake(const std::string& name) { return *cameras_.at(name); }
  hw::MotionLayer& motion() override { return world_.motion(); }
  const std::vector<hw::StageGroup>& stages() const override { return stages_; }
  void wait(double s) override { world_.advance(s); }
  double settle(double timeout_s) override { return world_.settle(timeout_s); }

 private:
  hw::SimulatedWorld world_;
  std::vector<hw::StageGroup> stages_;
  std::map<std::string, std::unique_ptr<FakeCamera>> cameras_;
};

Align000Calibration plausible_calibration() {
  Align000Calibration c;
  c.j1 = Eigen::Matrix3d();
  *c.j1 << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  c.j2 = Eigen::Matrix<double, 2, 3>();
  *c.j2 << 435, 0, 0, 0, -435, 0;
  c.j3 = Eigen::Matrix<double, 4, 3>();
  *c.j3 << 435, 0, 0, 0, 0, -435, 0, 435, 0, 0, 0, -435;
  c.v2_prime = Eigen::Vector2d(0, 1);
  c.v3_prime = Eigen::Vector2d(-1, 0);
  return c;
}

class Align000StateMachine : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(source_dir().empty()) << "LOUPE_SOURCE_DIR is not set";
    config_ = hw::load_bench_config(source_dir() / "assets/benches/paper000.json");
    bench_ = std::make_unique<FakeBench>(config_);
    folder_ = std::filesystem::temp_directory_path() /
              ("loupe_align000_sm_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(folder_);
  }
  void TearDown() override { std::filesystem::remove_all(folder_); }

  bool any_axis_moved() {
    for (const auto& axis : bench_->motion().axis_names()) {
      if (bench_->motion().status(axis).target != 0.0) return true;
    }
    return false;
  }

  hw::BenchConfig config_;
  std::unique_ptr<FakeBench> bench_;
  std::filesystem::path folder_;
};

TEST_F(Align000StateMachine, RefusesToStartWithoutACalibrationAndSaysWhatIsMissing) {
  Align000Calibration partial = plausible_calibration();
  partial.j3.reset();
  partial.v3_prime.reset();
  {
    Session session(folder_);
    Align000Procedure p(*bench_, config_, partial, &session);
    EXPECT_EQ(p.step(), ProcedureState::kFailed);
    EXPECT_NE(p.reason().find("refusing to start"), std::string::npos) << p.reason();
    EXPECT_NE(p.reason().find("J3"), std::string::npos) << p.reason();
    EXPECT_NE(p.reason().find("V3'"), std::string::npos) << p.reason();
    // What is missing is listed before the explanation (which names all it needs).
    const std::string missing = p.reason().substr(0, p.reason().find(" ("));
    EXPECT_EQ(missing.find("J1"), std::string::npos) << p.reason();
    EXPECT_EQ(bench_->fake("C1").grabs, 0);  // it did nothing
    EXPECT_FALSE(any_axis_moved());
    EXPECT_EQ(p.step(), ProcedureState::kFailed);  // and stays failed
  }
  const SessionLog log = read_session(folder_);
  const auto faults = log.of_kind(record_kind::kFault, "align000");
  ASSERT_EQ(faults.size(), 1u);
  EXPECT_NE(faults[0]->payload.dump().find("refusing to start"), std::string::npos);
}

TEST_F(Align000StateMachine, MissingFeaturesStopItSafelyWithTheReasonLogged) {
  {
    Session session(folder_);
    Align000Procedure p(*bench_, config_, plausible_calibration(), &session);
    EXPECT_EQ(p.step(), ProcedureState::kFailed);
    EXPECT_EQ(p.stage(), "measure B");
    EXPECT_NE(p.reason().find("missing features"), std::string::npos) << p.reason();
    // Blank frames: B cannot even be located, and the reason says where.
    EXPECT_NE(p.reason().find("could not locate B in C1"), std::string::npos) << p.reason();
    EXPECT_FALSE(any_axis_moved());
    EXPECT_FALSE(bench_->motion().any_moving());
  }
  const SessionLog log = read_session(folder_);
  bool stopped = false;
  for (const auto* r : log.of_kind(record_kind::kCommand, "align000")) {
    if (r->payload.value("command", "") == "stop all axes") stopped = true;
  }
  EXPECT_TRUE(stopped);
  EXPECT_EQ(log.of_kind(record_kind::kFault, "align000").size(), 1u);
}

TEST_F(Align000StateMachine, ALostFrameStopsIt) {
  bench_->fake("C2").lose_frames = 1;
  Align000Procedure p(*bench_, config_, plausible_calibration());
  EXPECT_EQ(p.step(), ProcedureState::kFailed);
  EXPECT_NE(p.reason().find("frame lost"), std::string::npos) << p.reason();
  EXPECT_NE(p.reason().find("C2"), std::string::npos) << p.reason();
}

TEST_F(Align000StateMachine, PausedItDoesNothingUntilResumed) {
  Align000Procedure p(*bench_, config_, plausible_calibration());
  p.pause();
  EXPECT_EQ(p.step(), ProcedureState::kPaused);
  EXPECT_EQ(p.steps(), 0);
  EXPECT_EQ(bench_->fake("C1").grabs, 0);
  p.resume();
  p.step();
  EXPECT_EQ(p.steps(), 1);
  EXPECT_EQ(bench_->fake("C1").grabs, 1);
}

TEST_F(Align000StateMachine, RejectsBadOptions) {
  Align000Options o;
  o.orientation_gains = {0.0, 0.0};
  EXPECT_THROW(Align000Procedure(*bench_, config_, plausible_calibration(), nullptr, o), Error);
  o = Align000Options::fast();
  o.position_threshold_mm = -1;
  EXPECT_THROW(Align000Procedure(*bench_, config_, plausible_calibration(), nullptr, o), Error);
  o = Align000Options::fast();
  o.fine_sign = 0.5;
  EXPECT_THROW(o.check(), Error);
}

TEST(Align000Calibration, ComesFromTheCalibrationSetsJacobians) {
  calib::CalibrationSet set;
  EXPECT_EQ(Align000Calibration::from_set(set).missing().size(), 5u);
  calib::ImageJacobiansEntry j;
  j.J1 = Eigen::Matrix3d::Identity();
  j.J2 << 1, 0, 0, 0, 1, 0;
  j.J3.setIdentity();
  j.V2_prime = {1, 0};
  set.jacobians = j;
  const auto c = Align000Calibration::from_set(set);
  ASSERT_EQ(c.missing().size(), 1u);
  EXPECT_EQ(c.missing()[0], "V3'");
  EXPECT_TRUE(c.j1->isIdentity());
}

TEST(AlignmentTruth, RelativeRotationAndLateralOffsetInAsFrame) {
  Scene scene;
  SceneModel a, b;
  a.name = "A";
  b.name = "B";
  a.world_from_model = Eigen::Translation3d(1, 2, 0) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  // B: turned 0.05 deg about A's X and 0.1 deg about A's Z, its tip 0.5 mm above A's top
  // (z = 30) and 3 um off along A's x.
  const Eigen::Isometry3d a_from_b = Eigen::Translation3d(0.003, 0, 30.5) *
                                     Eigen::AngleAxisd(0.1 * kPi / 180, Eigen::Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(0.05 * kPi / 180, Eigen::Vector3d::UnitX());
  b.world_from_model = a.world_from_model * a_from_b;
  scene.models = {a, b};
  const AlignmentError e = alignment_error(scene);
  EXPECT_NEAR(rad_to_deg(e.rotation_rad.x()), 0.05, 1e-4);
  EXPECT_NEAR(rad_to_deg(e.rotation_rad.z()), 0.1, 1e-4);
  EXPECT_NEAR(rad_to_deg(e.rotation_rad.y()), 0.0, 1e-4);
  EXPECT_NEAR(e.orientation_error_deg(), 0.1, 1e-4);
  // B's axis tilted about X crosses A's top 0.5 mm below the tip: y shifts by 0.5 sin(0.05 deg).
  EXPECT_NEAR(1000 * e.lateral_mm.x(), 3.0, 1e-3);
  EXPECT_NEAR(1000 * e.lateral_mm.y(), 1000 * 0.5 * std::tan(0.05 * kPi / 180), 1e-2);
  EXPECT_NEAR(e.gap_mm, 0.5, 1e-9);
  EXPECT_NEAR(e.position_error_um(), 3.0, 1e-3);
  EXPECT_EQ(to_json(e)["errors"].size(), 5u);
  Scene empty;
  EXPECT_THROW(alignment_error(empty), Error);
}

}  // namespace
}  // namespace loupe::assembly
