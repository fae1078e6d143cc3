// The calibration wizard's step 2 on paper 002's simulated bench, driven through the workstation
// model as the window drives it: with CCD-3's intrinsics in the set (here the simulated camera's
// own, as a perfect step 1 would give), the automatic pairs, the step-wise stages, the check points
// against the truth, a pair made by hand, the refusals, and the save (the overlay then draws
// through the virtual camera, also after the carrier moved).
#include "assembly/virtual_camera_wizard.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "assembly/calibration_set_update.h"
#include "assembly/eventually.h"
#include "assembly/test_folders.h"
#include "assembly/workstation.h"
#include "calib/calibration_set.h"
#include "core/line2d.h"
#include "hw/simulated_bench.h"

namespace loupe::assembly {
namespace {

using testing::source_dir;

using loupe::testing::eventually;

class VirtualCameraStep : public ::testing::Test {
 protected:
  virtual std::filesystem::path bench_file() { return source_dir() / "assets/benches/paper002.json"; }
  void SetUp() override {
    out_ = testing::fresh_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(out_);
    WorkstationOptions o;
    o.bench.bench_file = bench_file();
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
  // Step 1 as if perfect: the simulated camera's own intrinsics into the set.
  void save_true_intrinsics() {
    ws_->run_on_worker([&](WorkstationBench& b) {
      const auto& sim = dynamic_cast<const hw::SimulatedBench&>(b.bench());
      const Camera truth = sim.world().true_camera("CCD-3");
      calib::CameraIntrinsicsEntry k;
      k.intrinsics = truth.pinhole();
      k.image_width = truth.width;
      k.image_height = truth.height;
      k.avg_reprojection_error_px = 0.07;
      update_calibration_set(out_ / "calibration.yml", b.config().name,
                             [&](calib::CalibrationSet& set) { set.camera_or_add("CCD-3").intrinsics = k; });
      b.load_calibration(out_ / "calibration.yml");
    });
  }
  void run(const std::function<void()>& command) {
    const std::uint64_t done = ws_->state().commands_done;
    command();
    ASSERT_TRUE(eventually([&] { return ws_->state().commands_done > done; }, 60));
  }
  std::filesystem::path out_;
  std::unique_ptr<Workstation> ws_;
};

TEST_F(VirtualCameraStep, CalibratesCcd3FromTheAutomaticPairsAgainstTheTruthAndSaves) {
  // Before step 1, and for a camera without model edges: refused, saying why.
  run([&] { ws_->open_virtual_wizard("CCD-3"); });
  EXPECT_NE(ws_->state().message.find("step 1 first"), std::string::npos) << ws_->state().message;
  save_true_intrinsics();
  run([&] { ws_->open_virtual_wizard("CCD-1"); });
  EXPECT_NE(ws_->state().message.find("no model edges"), std::string::npos) << ws_->state().message;

  run([&] { ws_->open_virtual_wizard("CCD-3"); });
  ASSERT_TRUE(ws_->state().virtual_wizard) << ws_->state().message;
  ASSERT_TRUE(eventually([&] { return ws_->state().virtual_wizard->have_frame; }, 60));
  run([&] { ws_->virtual_find_pairs(); });
  VirtualWizardStatus w = *ws_->state().virtual_wizard;
  ASSERT_TRUE(w.error.empty()) << w.error;
  EXPECT_GE(w.accepted, 5) << w.message;
  for (const auto& p : w.pairs) {
    std::printf("  %-28s %s%s offset %.1f px %s\n", p.edge.c_str(), p.in_view ? "in view" : "out of view",
                p.found ? ", found" : "", p.offset_px, p.why.c_str());
  }

  // A procedure is refused while the wizard is open.
  run([&] { ws_->start_procedure("peg002", false); });
  EXPECT_NE(ws_->state().message.find("wizard is open"), std::string::npos) << ws_->state().message;

  run([&] { ws_->virtual_solve(); });
  w = *ws_->state().virtual_wizard;
  ASSERT_TRUE(w.solve) << w.error;
  const VirtualSolveShown& s = *w.solve;
  ASSERT_GE(s.stages.size(), 3u);
  EXPECT_EQ(s.stages[0].name, "alpha");
  EXPECT_EQ(s.stages[1].name, "beta");
  EXPECT_EQ(s.stages[2].name, "gamma");
  EXPECT_TRUE(s.rank_note.empty()) << s.rank_note;
  EXPECT_TRUE(s.ready) << s.reason;
  ASSERT_TRUE(s.check_saved_px && s.check_before_px);
  std::printf("check points against the truth: before %.2f px, saved %.2f px (step-wise %.2f px, intrinsics held %.2f px); "
              "h %.2f px (held %.2f px), sigma %.2f px; the two %.2f px apart; %s\n",
              *s.check_before_px, *s.check_saved_px, *s.check_stepwise_px, *s.check_held_px, s.stepwise_rms_px, s.held_rms_px,
              s.sigma_px, s.solutions_apart_px, s.choice.c_str());
  for (const auto& c : s.check_points) std::printf("  %-18s %.2f -> %.2f px\n", c.name.c_str(), c.before_px, c.saved_px);
  // Issue 14's target is 0.5 px; on this bench the simulated defocus puts the block's blurred
  // silhouettes 6-11 px outside their true place (see DefocusFreeBench below, and the notes of
  // 2026-12-20), so the check here is that the calibration takes the overlay most of the way.
  EXPECT_LT(*s.check_saved_px, 0.12 * *s.check_before_px);

  run([&] { ws_->virtual_save(); });
  w = *ws_->state().virtual_wizard;
  ASSERT_FALSE(w.saved.empty()) << w.error << ws_->state().message;
  const calib::CalibrationSet set = calib::load_calibration_set(out_ / "calibration.yml");
  ASSERT_TRUE(set.camera("CCD-3").virtual_camera);
  ASSERT_TRUE(set.camera("CCD-3").intrinsics) << "step 1's entry stays";
  EXPECT_NE(ws_->feed("CCD-3").calibration_note.find("virtual camera"), std::string::npos);

  // The carrier carries CCD-3: the overlay's virtual camera moves with it (the set holds it at the
  // stages' initial positions), so a check point stays where the wizard had it.
  double corner_before = -1;
  for (const auto& c : s.check_points) {
    if (c.name == "block corner_1") corner_before = c.saved_px;
  }
  ASSERT_GE(corner_before, 0);
  std::string carrier_x;
  double x0 = 0;
  for (const auto& a : ws_->state().axes) {
    if (a.role == hw::StageRole::kCarrier && carrier_x.empty()) {
      carrier_x = a.name;
      x0 = a.status.position;
    }
  }
  run([&] { ws_->jog(carrier_x, 0.05); });
  ASSERT_TRUE(eventually(
      [&] {
        for (const auto& a : ws_->state().axes) {
          if (a.name == carrier_x) return std::abs(a.status.position - x0 - 0.05) < 0.002 && !a.status.moving;
        }
        return false;
      },
      30));
  double corner_after = -1;
  ws_->run_on_worker([&](WorkstationBench& b) {
    const auto& sim = dynamic_cast<const hw::SimulatedBench&>(b.bench());
    const Scene nominal = b.overlay_scene();
    const Camera cam = b.overlay_camera("CCD-3", nominal).camera;
    const Scene truth = sim.world().true_scene();
    const SceneModel& nb = nominal.model("block");
    const SceneModel& tb = truth.model("block");
    corner_after = (cam.project(nb.world_from_model * nb.model->datum("corner_1").point) -
                    sim.world().true_camera("CCD-3").project(tb.world_from_model * tb.model->datum("corner_1").point))
                       .norm();
  });
  // Unconverted, it would move by the 50 um (17 px); the carrier's backlash (up to 2 um: 0.7 px)
  // is between the encoder the overlay follows and the true camera.
  EXPECT_NEAR(corner_after, corner_before, 1.0) << "after the carrier moved 50 um";

  // Reopened, the wizard starts from the saved virtual camera: its predictions lie on the edges.
  run([&] { ws_->close_wizard(); });
  run([&] { ws_->open_virtual_wizard("CCD-3"); });
  ASSERT_TRUE(ws_->state().virtual_wizard);
  EXPECT_NE(ws_->state().virtual_wizard->start.find("virtual camera"), std::string::npos);
  ASSERT_TRUE(eventually([&] { return ws_->state().virtual_wizard->have_frame; }, 60));
  run([&] { ws_->virtual_find_pairs(); });
  // Its predictions lie on the edges within the saved calibration's own residual (the start's
  // were 30-70 px off).
  const double saved_h = s.saves_held ? s.held_rms_px : s.stepwise_rms_px;
  const VirtualWizardStatus again = *ws_->state().virtual_wizard;  // a copy: state() returns one
  for (const auto& p : again.pairs) {
    if (p.found) {
      EXPECT_LT(std::abs(p.offset_px), 2.0 * saved_h + 1.0) << p.edge;
    }
  }
}

TEST_F(VirtualCameraStep, APairMadeByHandSnapsToTheEdgeAndTooFewPairsSayHowManyMore) {
  save_true_intrinsics();
  run([&] { ws_->open_virtual_wizard("CCD-3"); });
  ASSERT_TRUE(ws_->state().virtual_wizard) << ws_->state().message;
  ASSERT_TRUE(eventually([&] { return ws_->state().virtual_wizard->have_frame; }, 60));
  run([&] { ws_->virtual_find_pairs(); });
  VirtualWizardStatus w = *ws_->state().virtual_wizard;
  int found = -1;
  for (std::size_t i = 0; i < w.pairs.size(); ++i) {
    if (w.pairs[i].found && found < 0) found = static_cast<int>(i);
  }
  ASSERT_GE(found, 0);
  const VirtualPairShown edge = w.pairs[static_cast<std::size_t>(found)];
  // Click the model edge, then drag 3 px beside its image edge: the pair snaps onto it.
  run([&] { ws_->virtual_pick_edge(0.5 * (edge.predicted[0] + edge.predicted[1])); });
  ASSERT_EQ(ws_->state().virtual_wizard->picked_edge, found) << ws_->state().virtual_wizard->message;
  const Eigen::Vector2d d = (edge.image[1] - edge.image[0]).normalized(), n(-d.y(), d.x());
  const Eigen::Vector2d a = edge.image[0] + 0.2 * (edge.image[1] - edge.image[0]) + 3.0 * n;
  const Eigen::Vector2d b = edge.image[0] + 0.8 * (edge.image[1] - edge.image[0]) + 3.0 * n;
  run([&] { ws_->virtual_make_pair(a, b); });
  w = *ws_->state().virtual_wizard;
  const VirtualPairShown& made = w.pairs[static_cast<std::size_t>(found)];
  EXPECT_TRUE(made.manual) << w.error;
  const Line2d found_line = Line2d::through_points(edge.image[0], edge.image[1]);
  EXPECT_LT(std::abs(found_line.signed_distance(made.image[0])), 0.5);
  EXPECT_LT(std::abs(found_line.signed_distance(made.image[1])), 0.5);
  // A drag over plain background: refused, nothing changed.
  run([&] { ws_->virtual_pick_edge(0.5 * (edge.predicted[0] + edge.predicted[1])); });
  run([&] { ws_->virtual_make_pair(Eigen::Vector2d(30, 30), Eigen::Vector2d(30, 150)); });
  EXPECT_NE(ws_->state().message.find("no edge within"), std::string::npos) << ws_->state().message;

  // Three pairs cannot fix Psi's 9 parameters: it says how many more lines.
  int kept = 0;
  for (std::size_t i = 0; i < w.pairs.size(); ++i) {
    if (!w.pairs[i].accepted) continue;
    if (++kept > 3) run([&] { ws_->virtual_accept(static_cast<int>(i), false); });
  }
  run([&] { ws_->virtual_solve(); });
  w = *ws_->state().virtual_wizard;
  ASSERT_TRUE(w.solve);
  EXPECT_FALSE(w.solve->ready);
  EXPECT_NE(w.solve->rank_note.find("2 more lines needed"), std::string::npos) << w.solve->rank_note;
  run([&] { ws_->virtual_save(); });
  EXPECT_NE(ws_->state().message.find("not saved"), std::string::npos) << ws_->state().message;
  EXPECT_FALSE(calib::load_calibration_set(out_ / "calibration.yml").camera("CCD-3").virtual_camera);
}


// The same bench with CCD-3's depth-of-field blur off: the simulated defocus moves blurred
// silhouettes outwards by about half a blur sigma (measured 2026-12-20: the block's edges 6-11 px
// off their true lines with it, within 0.15 px without), which is the simulator's, not the
// calibration's. Without it the step-wise calibration and the pose with Zhang's intrinsics held
// put the block's check points within issue 14's 0.5 px of the truth. The rod's silhouettes are
// dropped, as an operator does for a part the registration then tracks: the rod and the block
// are placed independently within their tolerances, and one camera cannot sit on both.
class VirtualCameraStepWithoutDefocus : public VirtualCameraStep {
 protected:
  std::filesystem::path bench_file() override {
    std::ifstream in(source_dir() / "assets/benches/paper002.json");
    nlohmann::json bench = nlohmann::json::parse(in);
    bench["scene"] = (source_dir() / "assets/scenes/paper002.json").string();
    for (auto& c : bench["cameras"]) {
      if (c["name"] == "CCD-3") c["imaging"]["defocus"] = false;
    }
    const std::filesystem::path file = out_ / "paper002_no_defocus.json";
    std::ofstream(file) << bench.dump(1);
    return file;
  }
};

TEST_F(VirtualCameraStepWithoutDefocus, TheBlocksCheckPointsLandWithinHalfAPixelOfTheTruth) {
  save_true_intrinsics();
  run([&] { ws_->open_virtual_wizard("CCD-3"); });
  ASSERT_TRUE(ws_->state().virtual_wizard) << ws_->state().message;
  ASSERT_TRUE(eventually([&] { return ws_->state().virtual_wizard->have_frame; }, 60));
  run([&] { ws_->virtual_find_pairs(); });
  const VirtualWizardStatus found = *ws_->state().virtual_wizard;
  for (std::size_t i = 0; i < found.pairs.size(); ++i) {
    if (found.pairs[i].edge.find("rod") != std::string::npos && found.pairs[i].accepted) {
      run([&] { ws_->virtual_accept(static_cast<int>(i), false); });
    }
  }
  run([&] { ws_->virtual_solve(); });
  const VirtualWizardStatus w = *ws_->state().virtual_wizard;
  ASSERT_TRUE(w.solve) << w.error;
  EXPECT_TRUE(w.solve->ready) << w.solve->reason;
  double sum = 0;
  int n = 0;
  for (const auto& c : w.solve->check_points) {
    if (c.name.rfind("block", 0) != 0) continue;
    std::printf("  %-18s %.2f -> %.2f px saved (step-wise %.2f, intrinsics held %.2f)\n", c.name.c_str(), c.before_px,
                c.saved_px, c.stepwise_px, c.held_px);
    sum += c.saved_px;
    ++n;
  }
  ASSERT_GT(n, 0);
  std::printf("without defocus: %d pairs, the block's check points %.2f px from the truth; %s\n", w.accepted, sum / n,
              w.solve->choice.c_str());
  EXPECT_LT(sum / n, 0.5);
}

}  // namespace
}  // namespace loupe::assembly
