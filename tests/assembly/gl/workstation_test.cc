// The workstation model on paper 002's simulated bench, driven as the window drives it: live
// views reduced to their windows, a jog through the motion layer, the emergency stop latching and
// refusing the next jog, and a procedure in Step mode held at its first move, rejected, stopped
// with a consistent session.
#include "assembly/workstation.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>
#include <unistd.h>

#include "assembly/eventually.h"
#include "assembly/test_folders.h"
#include "assembly/session_replay.h"
#include "calib/calibration_set.h"
#include "hw/simulated_bench.h"

namespace loupe::assembly {
namespace {

using testing::source_dir;

using loupe::testing::eventually;

const AxisState& axis(const WorkstationState& s, const std::string& name) {
  for (const auto& a : s.axes) {
    if (a.name == name) return a;
  }
  throw Error("no axis " + name);
}

TEST(Workstation, ABenchFileWithErrorsIsShownAndRefusesCommands) {
  const auto dir = testing::fresh_dir("bad_bench");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "bench.json") << "{\"name\": \"broken\", \"stages\": 3}";
  WorkstationOptions o;
  o.bench.bench_file = dir / "bench.json";
  Workstation ws(o);
  ASSERT_TRUE(eventually([&] { return !ws.state().error.empty(); }, 30));
  EXPECT_FALSE(ws.state().ready);
  EXPECT_NE(ws.state().error.find("bench.json"), std::string::npos) << ws.state().error;
  const std::uint64_t done = ws.state().commands_done;
  ws.jog("cx", 0.01);
  ASSERT_TRUE(eventually([&] { return ws.state().commands_done > done; }, 10));
  EXPECT_NE(ws.state().message.find("not open"), std::string::npos) << ws.state().message;
  std::filesystem::remove_all(dir);
}

TEST(Workstation, Align000WithoutJacobiansIsRefusedWithTheReason) {
  const auto out = testing::fresh_dir("refused");
  WorkstationOptions o;
  o.bench.bench_file = source_dir() / "assets/benches/paper000.json";
  o.out_dir = out;
  o.live = false;
  Workstation ws(o);
  ASSERT_TRUE(eventually([&] { return ws.state().ready || !ws.state().error.empty(); }, 60));
  ASSERT_TRUE(ws.state().ready) << ws.state().error;
  EXPECT_EQ(ws.state().procedures, (std::vector<std::string>{"jacobian calibration", "align000"}));
  const std::uint64_t done = ws.state().commands_done;
  ws.start_procedure("align000", true);
  ASSERT_TRUE(eventually([&] { return ws.state().commands_done > done; }, 10));
  EXPECT_NE(ws.state().message.find("image Jacobians"), std::string::npos) << ws.state().message;
  EXPECT_FALSE(ws.state().procedure);
  EXPECT_FALSE(std::filesystem::exists(out / "align000_session")) << "no session folder for a refused start";
  std::filesystem::remove_all(out);
}

TEST(Workstation, ACalibrationSetsCameraIsShownCalibratedWithItsResidualAndAge) {
  const auto dir = testing::fresh_dir("calibrated");
  std::filesystem::create_directories(dir);
  calib::CalibrationSet set;
  set.bench_name = "paper 002";
  calib::CameraIntrinsicsEntry k;
  k.intrinsics = PinholeIntrinsics::from_K((Eigen::Matrix3d() << 20000, 0, 1224, 0, 20000, 1025, 0, 0, 1).finished());
  k.image_width = 2448;
  k.image_height = 2050;
  k.avg_reprojection_error_px = 0.21;
  set.camera_or_add("CCD-3").intrinsics = k;
  calib::save_calibration_set(set, dir / "set.yml");
  WorkstationOptions o;
  o.bench.bench_file = source_dir() / "assets/benches/paper002.json";
  o.bench.calibration_file = dir / "set.yml";
  o.live = false;
  Workstation ws(o);
  ASSERT_TRUE(eventually([&] { return ws.state().ready || !ws.state().error.empty(); }, 60));
  ASSERT_TRUE(ws.state().ready) << ws.state().error;
  const CameraFeedState f = ws.feed("CCD-3");
  EXPECT_TRUE(f.calibrated);
  EXPECT_NE(f.calibration_note.find("rms 0.21 px"), std::string::npos) << f.calibration_note;
  EXPECT_NE(f.calibration_note.find(" old"), std::string::npos) << f.calibration_note;
  EXPECT_FALSE(ws.feed("CCD-1").calibrated);
  std::filesystem::remove_all(dir);
}

class WorkstationOnPeg002Bench : public ::testing::Test {
 protected:
  void SetUp() override {
    out_ = testing::fresh_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    WorkstationOptions o;
    o.bench.bench_file = source_dir() / "assets/benches/paper002.json";
    o.calibration_target_model = source_dir() / "assets/models/chessboard.glb";
    o.out_dir = out_;
    o.default_view = {320, 268};
    ws_ = std::make_unique<Workstation>(o);
    ASSERT_TRUE(eventually([&] { return ws_->state().ready || !ws_->state().error.empty(); }, 60)) << "bench not open";
    ASSERT_TRUE(ws_->state().ready) << ws_->state().error;
  }
  void TearDown() override {
    ws_.reset();
    std::filesystem::remove_all(out_);
  }
  // The carrier's X axis (the first translation of the carrier).
  std::string carrier_x() const {
    for (const auto& a : ws_->state().axes) {
      if (a.role == hw::StageRole::kCarrier) return a.name;
    }
    return "";
  }
  void wait_commands(std::uint64_t done) {
    ASSERT_TRUE(eventually([&] { return ws_->state().commands_done >= done; }, 30));
  }
  std::filesystem::path out_;
  std::unique_ptr<Workstation> ws_;
};

TEST_F(WorkstationOnPeg002Bench, ViewsShowEachCameraReducedToItsWindow) {
  const WorkstationState s = ws_->state();
  ASSERT_EQ(s.cameras, (std::vector<std::string>{"CCD-1", "CCD-2", "CCD-3"}));
  EXPECT_EQ(s.paper, "peg002");
  for (const auto& cam : s.cameras) {
    ASSERT_TRUE(eventually([&] { return ws_->feed(cam).view != nullptr; }, 60)) << cam;
    const CameraFeedState f = ws_->feed(cam);
    EXPECT_LE(f.view->image.cols, 320) << cam;
    EXPECT_EQ(f.view->image.size(), f.view->window.view_size);
    EXPECT_EQ(f.full->size(), f.sensor) << cam;
    EXPECT_EQ(f.view->overlay.size(), f.view->image.size()) << cam << ": the overlay has the view's size";
    EXPECT_FALSE(f.calibrated);
    EXPECT_EQ(f.calibration_note, "uncalibrated (nominal)");
  }
  // A zoomed window: the worker re-reduces the kept frame at once.
  const ViewWindow zoomed{cv::Rect(1000, 800, 100, 80), cv::Size(400, 320)};
  ws_->set_view_window("CCD-3", zoomed);
  ASSERT_TRUE(eventually([&] { return ws_->feed("CCD-3").view->window == zoomed; }, 30));
  const CameraFeedState f = ws_->feed("CCD-3");
  EXPECT_EQ(f.view->image.at<uchar>(0, 0), f.full->at<uchar>(800, 1000)) << "4x magnified: nearest pixel";
}

TEST_F(WorkstationOnPeg002Bench, JogMovesOneStepAndEmergencyStopRefusesTheNext) {
  const std::string x = carrier_x();
  ASSERT_FALSE(x.empty());
  const double before = axis(ws_->state(), x).status.target;
  std::uint64_t done = ws_->state().commands_done;
  ws_->jog(x, 0.010);
  wait_commands(++done);
  EXPECT_NEAR(axis(ws_->state(), x).status.target, before + 0.010, 1e-9);
  // The simulated stage gets there on the bench's clock, which follows the wall clock while idle.
  EXPECT_TRUE(eventually([&] { return std::abs(axis(ws_->state(), x).status.position - (before + 0.010)) < 0.0015; }, 30));

  ws_->emergency_stop("test");
  ASSERT_TRUE(ws_->state().fault);  // at once, not after the queue
  EXPECT_NE(ws_->state().fault->find("emergency stop"), std::string::npos);
  const std::uint64_t seq = ws_->state().message_seq;
  ws_->jog(x, 0.010);
  wait_commands(++done);
  EXPECT_GT(ws_->state().message_seq, seq);
  EXPECT_NE(ws_->state().message.find("fault latched"), std::string::npos) << ws_->state().message;
  EXPECT_NEAR(axis(ws_->state(), x).status.target, before + 0.010, 1e-9) << "the refused jog did not move";

  ws_->clear_fault();
  wait_commands(++done);
  EXPECT_FALSE(ws_->state().fault);
  // Outside the soft limits: refused with the reason.
  ws_->go_to(x, 1e6);
  wait_commands(++done);
  EXPECT_NE(ws_->state().message.find("soft limits"), std::string::npos) << ws_->state().message;
}

TEST_F(WorkstationOnPeg002Bench, StepModeHoldsTheFirstMoveAndRejectingItStopsSafely) {
  ws_->start_procedure("peg002", true);
  ASSERT_TRUE(eventually([&] {
    const auto s = ws_->state();
    return s.procedure && (s.procedure->pending || is_finished(s.procedure->state));
  }, 120));
  WorkstationState s = ws_->state();
  ASSERT_TRUE(s.procedure->pending) << s.procedure->reason;
  const PendingMove m = *s.procedure->pending;
  EXPECT_EQ(m.procedure, "peg002");
  EXPECT_FALSE(m.targets.empty());
  EXPECT_FALSE(s.procedure->checklist.empty());
  // Held: the axes are where they were while the move waits.
  std::map<std::string, double> targets;
  for (const auto& a : s.axes) targets[a.name] = a.status.target;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (const auto& a : ws_->state().axes) EXPECT_EQ(a.status.target, targets[a.name]) << a.name;
  // A jog while a procedure runs is refused.
  const std::uint64_t seq = ws_->state().message_seq;
  ws_->jog(m.targets[0].first, 0.001);
  EXPECT_GT(ws_->state().message_seq, seq);

  EXPECT_TRUE(ws_->reject_move("test rejects it"));
  ASSERT_TRUE(eventually([&] { return is_finished(ws_->state().procedure->state); }, 30));
  s = ws_->state();
  EXPECT_EQ(s.procedure->state, ProcedureState::kAborted);
  EXPECT_NE(s.procedure->reason.find("test rejects it"), std::string::npos) << s.procedure->reason;
  for (const auto& a : s.axes) EXPECT_EQ(a.status.target, targets[a.name]) << a.name << " moved";
  // The session is complete and readable.
  ASSERT_FALSE(s.procedure->session_dir.empty());
  ws_.reset();  // closes everything
  const SessionLog log = read_session(s.procedure->session_dir);
  EXPECT_FALSE(log.records.empty());
  EXPECT_TRUE(log.ended_cleanly);
}

TEST_F(WorkstationOnPeg002Bench, ClickMeasuresTheModelPointAndKeyboardJogFollowsTheImage) {
  // The hole centre's projection in CCD-3 (through the overlay's camera) hits the rod near it.
  Eigen::Vector2d pixel;
  Eigen::Vector3d hole;
  ws_->run_on_worker([&](WorkstationBench& b) {
    const Scene scene = b.overlay_scene();
    const SceneModel& rod = scene.model("rod");
    hole = rod.world_from_model * rod.model->datum("hole_centre").point;
    // Just beside the hole (its centre is empty): 0.1 mm along the camera's x.
    const Camera cam = b.overlay_camera("CCD-3").camera;
    pixel = cam.project(hole + 0.1 * (cam.cam_from_world.linear().transpose() * Eigen::Vector3d::UnitX()));
  });
  ws_->measure("CCD-3", pixel, false);
  ASSERT_TRUE(eventually([&] { return ws_->state().first_point.has_value(); }, 30));
  const PointMeasurement m = *ws_->state().first_point;
  ASSERT_TRUE(m.hit);
  EXPECT_EQ(m.model, "rod");
  EXPECT_LT((m.world_mm - hole).norm(), 0.2) << "the rod's face around the hole";
  ws_->measure("CCD-3", pixel + Eigen::Vector2d(20, 0), true);
  ASSERT_TRUE(eventually([&] { return ws_->state().second_point.has_value(); }, 30));
  EXPECT_TRUE(ws_->state().second_point->hit);

  // Right in CCD-1's image: the carrier moves along CCD-1's x axis in the world.
  std::map<std::string, double> before;
  for (const auto& a : ws_->state().axes) before[a.name] = a.status.target;
  Eigen::Vector3d cam_x;
  ws_->run_on_worker([&](WorkstationBench& b) {
    cam_x = b.overlay_camera("CCD-1").camera.cam_from_world.linear().transpose() * Eigen::Vector3d::UnitX();
  });
  const std::uint64_t done = ws_->state().commands_done;
  ws_->jog_in_view("CCD-1", "carrier", {1, 0, 0}, 0.01);
  wait_commands(done + 1);
  Eigen::Vector3d moved = Eigen::Vector3d::Zero();
  const WorkstationState s = ws_->state();
  EXPECT_TRUE(s.message.empty()) << s.message;
  int k = 0;
  for (const auto& a : s.axes) {
    if (a.role != hw::StageRole::kCarrier) continue;
    moved(k++) = a.status.target - before[a.name];  // the carrier's axes are world X, Y, Z
  }
  EXPECT_NEAR(moved.norm(), 0.01, 1e-6);
  EXPECT_GT(moved.normalized().dot(cam_x), 0.99);
}

// The mean distance (px) between where the overlay puts the rod's feature points in CCD-3 (the
// overlay's scene through the overlay's camera) and where the true camera sees the true ones.
double overlay_error_px(Workstation& ws) {
  const Scene shown = ws.overlay_scene();
  double sum = 0;
  int n = 0;
  ws.run_on_worker([&](WorkstationBench& b) {
    const auto& sim = dynamic_cast<const hw::SimulatedBench&>(b.bench());
    const Scene truth = sim.world().true_scene();
    const Camera true_cam = sim.world().true_camera("CCD-3");
    const Camera cam = b.overlay_camera("CCD-3").camera;
    for (const char* d : {"hole_centre", "edge_point_1", "edge_point_2"}) {
      const Eigen::Vector3d p = shown.model("rod").world_from_model * shown.model("rod").model->datum(d).point;
      const Eigen::Vector3d q = truth.model("rod").world_from_model * truth.model("rod").model->datum(d).point;
      sum += (cam.project(p) - true_cam.project(q)).norm();
      ++n;
    }
  });
  return sum / n;
}

TEST_F(WorkstationOnPeg002Bench, TrackRegistersTheRodAndTheOverlayFollowsIt) {
  ASSERT_TRUE(eventually([&] { return ws_->feed("CCD-3").view != nullptr; }, 60));
  const double nominal_px = overlay_error_px(*ws_);
  ws_->set_tracking(true);
  ASSERT_TRUE(eventually([&] {
    const auto s = ws_->state();
    const auto it = s.track.find("CCD-3");
    return it != s.track.end() && it->second.frames >= 3;
  }, 60));
  const TrackStatus t = ws_->state().track.at("CCD-3");
  EXPECT_EQ(t.model, "rod");
  EXPECT_FALSE(t.lost) << t.lost_reason;
  const double tracked_px = overlay_error_px(*ws_);
  std::printf("overlay of the rod's features in CCD-3 against the truth: nominal %.2f px, tracked %.2f px "
              "(e_av %.2f px, %d iterations, %.0f ms)\n", nominal_px, tracked_px, t.e_av_px, t.iterations, t.ms);
  // Issue 13: after registration the overlay lies within 1 px of the truth (the uncalibrated
  // nominal camera puts it 80 px off on this bench; the coarse edge search bridges that).
  EXPECT_LT(tracked_px, 1.0);
  EXPECT_LT(tracked_px, nominal_px);
  ws_->set_tracking(false);
  EXPECT_NEAR(overlay_error_px(*ws_), nominal_px, 1e-9) << "Track off: the nominal pose again";
}

TEST_F(WorkstationOnPeg002Bench, ACameraThatStopsDeliveringIsShownWithSinceWhen) {
  ASSERT_TRUE(eventually([&] { return ws_->feed("CCD-1").view != nullptr; }, 60));
  ws_->run_on_worker([](WorkstationBench& b) {
    dynamic_cast<hw::SimulatedBench&>(b.bench()).faults().drop_frames("CCD-1", 1000000);
  });
  ASSERT_TRUE(eventually([&] { return !ws_->feed("CCD-1").error.empty(); }, 30));
  const CameraFeedState f = ws_->feed("CCD-1");
  EXPECT_NE(f.error.find("frame lost"), std::string::npos) << f.error;
  EXPECT_GT(f.error_since_s, 0.0);
  EXPECT_NE(f.view, nullptr) << "the last good frame stays in view";
  // The other cameras go on.
  const std::uint64_t id = ws_->feed("CCD-2").view->frame_id;
  EXPECT_TRUE(eventually([&] { return ws_->feed("CCD-2").view->frame_id > id; }, 30));
}

TEST_F(WorkstationOnPeg002Bench, AStageFaultMidProcedureStopsItWithTheReasonAndAReport) {
  // The jaws jam: peg002's first move (opening them) never arrives.
  ws_->run_on_worker([](WorkstationBench& b) { dynamic_cast<hw::SimulatedBench&>(b.bench()).faults().stall_axis("jaws"); });
  ws_->start_procedure("peg002", false);
  ASSERT_TRUE(eventually([&] {
    const auto s = ws_->state();
    return s.procedure && is_finished(s.procedure->state) && !s.procedure->report.empty();
  }, 120));
  const WorkstationState s = ws_->state();
  EXPECT_EQ(s.procedure->state, ProcedureState::kFailed);
  EXPECT_NE(s.procedure->reason.find("did not reach its target"), std::string::npos) << s.procedure->reason;
  EXPECT_TRUE(std::filesystem::exists(s.procedure->report));
  for (const auto& a : s.axes) EXPECT_FALSE(a.status.moving && a.name != "jaws") << a.name << " still moving";
  // The window shows why in its log.
  bool logged = false;
  for (const auto& line : ws_->log_lines()) logged = logged || line.text.find("did not reach") != std::string::npos;
  EXPECT_TRUE(logged);
}

}  // namespace
}  // namespace loupe::assembly
