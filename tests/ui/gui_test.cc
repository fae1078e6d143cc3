// The operator window in a real window (run under xvfb-run), driven through ImGui's io at the
// widgets' recorded rectangles: a jog button moves its axis by one step, Escape latches the
// emergency stop and the next jog is refused, and paper 002's peg-in-hole runs in Step mode to
// the end, each move accepted in the window, checked against the bench's truth. Screenshots of
// each state are kept in the build's test_artifacts/.
#include "ui/gui_app.h"

#include <gtest/gtest.h>

#include "core/line2d.h"

#include <cstdlib>
#include <unistd.h>
#include <filesystem>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "hw/simulated_bench.h"
#include "assembly/alignment_truth.h"
#include "assembly/peg002_procedure.h"
#include "calib/calibration_set.h"

namespace loupe::ui {
namespace {

std::filesystem::path source_dir() {
  const char* s = std::getenv("LOUPE_SOURCE_DIR");
  return s ? std::filesystem::path(s) : std::filesystem::path();
}

std::filesystem::path artifact(const std::string& name) {
  std::filesystem::create_directories(LOUPE_TEST_ARTIFACT_DIR);
  return std::filesystem::path(LOUPE_TEST_ARTIFACT_DIR) / name;
}

const assembly::AxisState* find_axis(const assembly::WorkstationState& s, hw::StageRole role) {
  for (const auto& a : s.axes) {
    if (a.role == role) return &a;
  }
  return nullptr;
}

double target_of(const assembly::WorkstationState& s, const std::string& name) {
  for (const auto& a : s.axes) {
    if (a.name == name) return a.status.target;
  }
  return NAN;
}

class Gui : public ::testing::Test {
 protected:
  virtual std::string bench_file() const { return "paper002.json"; }
  virtual void adjust(GuiOptions&) const {}
  void SetUp() override {
    if (std::getenv("DISPLAY") == nullptr) GTEST_SKIP() << "no display (run under xvfb-run)";
    // ctest runs each test in its own process, side by side: a folder of its own.
    out_ = std::filesystem::temp_directory_path() /
           ("loupe_gui_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(out_);
    GuiOptions o;
    o.workstation.bench.bench_file = source_dir() / "assets/benches" / bench_file();
    o.workstation.out_dir = out_;
    o.workstation.calibration_target_model = source_dir() / "assets/models/chessboard.glb";
    o.width = 1500;
    o.height = 950;
    adjust(o);
    app_ = std::make_unique<GuiApp>(o);
    ASSERT_TRUE(app_->run_until([&] { return ws().state().ready || !ws().state().error.empty(); }, 60));
    ASSERT_TRUE(ws().state().ready) << ws().state().error;
  }
  void TearDown() override {
    app_.reset();
    std::filesystem::remove_all(out_);
  }
  assembly::Workstation& ws() { return app_->workstation(); }
  // Clicks a widget and runs frames until the driver has delivered the click.
  void click(const std::string& id) {
    app_->driver().click(id);
    ASSERT_TRUE(app_->run_until([&] { return app_->driver().idle(); }, 10)) << id;
    ASSERT_TRUE(app_->driver().missing_widget().empty()) << "not drawn: " << app_->driver().missing_widget();
  }
  // Does `input` (a click, a key) and runs frames until the window has handed the worker a command
  // and the worker has carried out every command it holds. The bound is generous: the worker runs
  // at low priority and, beside other tests on a loaded machine, a frame can take seconds.
  void input_then_settle(const std::function<void()>& input, const std::string& what) {
    const std::uint64_t queued = ws().state().commands_queued;
    input();
    const bool settled = app_->run_until([&] {
      const auto s = ws().state();
      return app_->driver().idle() && s.commands_queued > queued && s.commands_done == s.commands_queued;
    }, 60);
    const auto s = ws().state();
    ASSERT_TRUE(settled) << what << ": " << (app_->driver().idle() ? "" : "the input was not delivered; ")
                         << (s.commands_queued > queued ? "" : "the window handed the worker no command; ")
                         << "the worker has done " << s.commands_done << " of " << s.commands_queued << " commands";
  }
  std::filesystem::path out_;
  std::unique_ptr<GuiApp> app_;
};

// Accepts every move the procedure proposes until it finishes; returns how many were accepted.
int accept_until_finished(GuiApp& app, double timeout_s, const std::filesystem::path& first_shot = {}) {
  int accepted = 0;
  std::string last_clicked;  // the pending move accepted last: a state read before the worker took it
                             // still shows it, and a second click would find no button
  app.run_until([&] {
    const auto s = app.workstation().state();
    if (!s.procedure) return false;
    if (s.procedure->pending && app.driver().idle()) {
      const auto& p = *s.procedure->pending;
      std::string key = p.stage + "|" + std::to_string(p.step) + "|" + p.why;
      for (const auto& [axis, target] : p.targets) key += "|" + axis + "=" + std::to_string(target);
      if (key != last_clicked) {
        if (accepted == 0 && !first_shot.empty()) app.screenshot(first_shot);
        app.driver().click("move_accept");
        last_clicked = key;
        ++accepted;
      }
    }
    return assembly::is_finished(s.procedure->state);
  }, timeout_s);
  return accepted;
}

TEST_F(Gui, JogButtonMovesOneStepEscapeLatchesTheStopAndRefusesTheNextJog) {
  // Every camera's view shows a frame.
  ASSERT_TRUE(app_->run_until([&] {
    for (const auto& cam : ws().state().cameras) {
      if (!ws().feed(cam).view) return false;
    }
    return true;
  }, 90));
  app_->screenshot(artifact("gui_live.png"));

  const assembly::AxisState* x = find_axis(ws().state(), hw::StageRole::kCarrier);
  ASSERT_NE(x, nullptr);
  const std::string name = x->name;
  const double before = x->status.target;
  input_then_settle([&] { app_->driver().click("jog+:" + name); }, "jog+ button");  // the default step: 1 um
  EXPECT_NEAR(target_of(ws().state(), name), before + 0.001, 1e-9);

  app_->driver().press_key(GLFW_KEY_ESCAPE);
  ASSERT_TRUE(app_->run_until([&] { return app_->driver().idle(); }, 10));
  ASSERT_TRUE(ws().state().fault) << "Escape latches the emergency stop";
  app_->screenshot(artifact("gui_estop.png"));
  input_then_settle([&] { app_->driver().click("jog+:" + name); }, "jog+ button with the stop latched");
  EXPECT_NEAR(target_of(ws().state(), name), before + 0.001, 1e-9) << "refused while the fault is latched";
  EXPECT_NE(ws().state().message.find("fault latched"), std::string::npos) << ws().state().message;
  click("clear_fault");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().fault; }, 10));
  // The button does what the key does.
  click("estop");
  ASSERT_TRUE(ws().state().fault) << "the EMERGENCY STOP button latches the stop";
  click("clear_fault");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().fault; }, 10));

  // A click on CCD-3's view measures the model point under it; the right arrow, with the cursor
  // over that view, jogs the keyboard's stage (the carrier, which carries CCD-3) by 10 um.
  const auto view = app_->window().rects().find("view:CCD-3");
  ASSERT_TRUE(view);
  input_then_settle([&] { app_->driver().click_at(view->cx(), view->cy()); }, "click on CCD-3's view");
  ASSERT_TRUE(ws().state().first_point.has_value());
  EXPECT_EQ(ws().state().first_point->camera, "CCD-3");
  const double x_before = target_of(ws().state(), name);
  input_then_settle([&] { app_->driver().press_key(GLFW_KEY_RIGHT); }, "right arrow over CCD-3's view");
  const auto s = ws().state();
  EXPECT_EQ(s.message.find("cannot move"), std::string::npos) << s.message;
  std::string targets;
  for (const auto& a : s.axes) targets += a.name + "=" + std::to_string(a.status.target) + " ";
  EXPECT_GT(std::abs(target_of(s, name) - x_before), 0.005) << "CCD-3's image x is mostly the carrier's X: " << targets;
  app_->screenshot(artifact("gui_measure.png"));

  // The wheel over CCD-3's view zooms in about the cursor: the worker is asked for, and delivers,
  // a smaller part of the image around the view's centre.
  app_->driver().scroll_at(view->cx(), view->cy(), 3.0f);
  ASSERT_TRUE(app_->run_until([&] {
    const auto f = ws().feed("CCD-3");
    return app_->driver().idle() && f.view && f.view->window.image_rect.height < f.sensor.height / 1.5;
  }, 20));
  const auto f = ws().feed("CCD-3");
  const cv::Rect& r = f.view->window.image_rect;
  EXPECT_NEAR(r.y + r.height / 2.0, f.sensor.height / 2.0, 0.1 * f.sensor.height) << "zoomed about the cursor";
}

TEST_F(Gui, Peg002InStepModeToTheInsertionAcceptingEachMove) {
  click("proc_step");
  const int accepted = accept_until_finished(*app_, 400, artifact("gui_step_pending.png"));
  ASSERT_TRUE(assembly::is_finished(ws().state().procedure->state)) << "peg002 did not finish";
  app_->screenshot(artifact("gui_peg002_done.png"));
  const auto s = ws().state();
  EXPECT_GT(accepted, 3);
  // What the window reports agrees with the truth. peg002's accuracy is a distribution over
  // benches, measured by `loupe trials`; on this bench, with CCD-3's intrinsics from imaged
  // chessboard views (as an operator gets them), the tip reaches the hole's entrance about at the
  // 10 um clearance (10.3 um seen; 7.3 um when the corners were projected through the true
  // camera). So: a success must have the tip inside the clearance; a failure must be the contact
  // at the entrance, latched by the motion layer (nothing moves on), with the truth beyond it.
  double lateral_um = NAN;
  bool fault_latched = false;
  ws().run_on_worker([&](assembly::WorkstationBench& b) {
    const auto* sim = dynamic_cast<const hw::SimulatedBench*>(&b.bench());
    ASSERT_NE(sim, nullptr);
    const assembly::Peg002TruthError e = assembly::peg002_truth_error(sim->world().true_scene(), "rod", "peg");
    lateral_um = 1000 * e.lateral_mm();
    fault_latched = b.bench().motion().fault().has_value();
  });
  if (s.procedure->state == assembly::ProcedureState::kSucceeded) {
    EXPECT_LT(lateral_um, 10.0);
  } else {
    EXPECT_EQ(s.procedure->state, assembly::ProcedureState::kFailed);
    EXPECT_NE(s.procedure->reason.find("contact: peg 'peg' touches 'rod'"), std::string::npos) << s.procedure->reason;
    EXPECT_TRUE(fault_latched);
    EXPECT_GT(lateral_um, 9.0) << "a contact with the tip well inside the clearance";
    std::printf("peg002 in the window: contact at the entrance, %.2f um off the hole axis (truth)\n", lateral_um);
  }

  // Replay the session just written: its frames step through the views.
  click("replay_open");
  ASSERT_TRUE(app_->run_until([&] { return ws().state().replay && ws().state().replay->index == 0; }, 30))
      << ws().state().message;
  const int frames = ws().state().replay->frames;
  EXPECT_GT(frames, 3);
  click("replay_next");
  ASSERT_TRUE(app_->run_until([&] { return ws().state().replay->index == 1; }, 30));
  EXPECT_FALSE(ws().state().replay->camera.empty());
  EXPECT_EQ(ws().state().replay->procedure, "peg002");
  app_->screenshot(artifact("gui_replay.png"));
  click("replay_close");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().replay; }, 30));
}

class GuiOnPaper000Bench : public Gui {
 protected:
  std::string bench_file() const override { return "paper000.json"; }
  // The Jacobian run and align000 grab hundreds of frames: the views show the procedure's own
  // frames, no extra live ones, and the UI draws 10 times a second, so the test stays cheap.
  void adjust(GuiOptions& o) const override {
    o.workstation.live = false;
    o.max_fps = 10;
  }
};

// Paper 000 from the window: the Jacobian calibration in Run mode (saved into the calibration set,
// the wizard's step 3), then align000 in Step mode to the insertion, each move accepted, against
// the truth.
TEST_F(GuiOnPaper000Bench, JacobiansThenAlign000InStepModeToTheInsertion) {
  click("proc_run");
  // Half way: the live plot of each axis's image change against the move commanded.
  ASSERT_TRUE(app_->run_until([&] {
    const auto s = ws().state();
    return s.procedure && s.procedure->jacobian_live && s.procedure->jacobian_live->total > 0 &&
           2 * s.procedure->jacobian_live->done >= s.procedure->jacobian_live->total;
  }, 400));
  app_->screenshot(artifact("gui_jacobians_live.png"));
  ASSERT_TRUE(app_->run_until([&] {
    const auto s = ws().state();
    return s.procedure && assembly::is_finished(s.procedure->state);
  }, 400));
  ASSERT_EQ(ws().state().procedure->state, assembly::ProcedureState::kSucceeded) << ws().state().procedure->reason;
  EXPECT_EQ(ws().state().procedure->name, "jacobian calibration");
  // The wizard's step 3: the run's Jacobians, with their conditioning, into the calibration set.
  ASSERT_FALSE(ws().state().jacobians_summary.empty());
  // Its live plot: every measured move, per axis; and the sign check of each axis.
  const auto live = ws().state().procedure->jacobian_live;
  ASSERT_TRUE(live);
  EXPECT_EQ(live->done, live->total);
  EXPECT_EQ(live->rotation_axes.size(), 3u);
  EXPECT_FALSE(live->rotation_samples.empty());
  EXPECT_FALSE(live->translation_samples.empty());
  bool signs = false;
  for (const auto& line : ws().state().jacobians_summary) {
    signs |= line.find("sign check") != std::string::npos;
    EXPECT_EQ(line.find("AGAINST THE BENCH FILE"), std::string::npos) << line;
  }
  EXPECT_TRUE(signs);
  app_->screenshot(artifact("gui_jacobians_done.png"));
  click("save_jacobians");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().jacobians_saved.empty(); }, 30)) << ws().state().message;
  const calib::CalibrationSet set = calib::load_calibration_set(out_ / "calibration.yml");
  ASSERT_TRUE(set.jacobians.has_value());
  EXPECT_GT(set.jacobians->J3.norm(), 0.0);
  click("proc_step");  // the choice moved on to align000
  ASSERT_TRUE(app_->run_until([&] { return ws().state().procedure && ws().state().procedure->name == "align000"; }, 30));
  const int accepted = accept_until_finished(*app_, 500);
  app_->screenshot(artifact("gui_align000_done.png"));
  const auto s = ws().state();
  ASSERT_TRUE(assembly::is_finished(s.procedure->state));
  EXPECT_EQ(s.procedure->state, assembly::ProcedureState::kSucceeded) << s.procedure->reason;
  EXPECT_GT(accepted, 5);
  // Against the truth: inserted without contact (the bench checks it), B's axis along A's.
  ws().run_on_worker([&](assembly::WorkstationBench& b) {
    const auto& sim = dynamic_cast<const hw::SimulatedBench&>(b.bench());
    const assembly::AlignmentError e = assembly::alignment_error(sim.world().true_scene());
    EXPECT_LT(e.orientation_error_deg(), 0.2);
    EXPECT_FALSE(sim.world().contact()) << *sim.world().contact();
  });
}

}  // namespace
}  // namespace loupe::ui

namespace loupe::ui {
namespace {

class GuiWizard : public Gui {
 protected:
  void adjust(GuiOptions& o) const override {
    o.workstation.calibration_target_model = source_dir() / "assets/models/chessboard.glb";
  }
};

// The calibration wizard's step 1 from the window alone: open it on CCD-3, let the simulated
// holder show the chessboard at every suggested pose (Auto), calibrate, apply the advice until the
// light is green, look at one view's residuals, save; against the simulated camera's truth. On
// the way: a board given by its squares is refused, a solve with no views is refused, a procedure
// is refused while the wizard is open, and the views kept resume after the wizard is closed and
// opened again.
TEST_F(GuiWizard, Ccd3IntrinsicsFromTheWindowAgainstTheTruth) {
  // A board typed by its squares (17 x 10) instead of its inner corners: refused, saying so.
  calib::BoardSpec by_squares;
  by_squares.size = cv::Size(17, 10);
  by_squares.square_mm = 0.2;
  ws().open_wizard("CCD-3", by_squares);
  ASSERT_TRUE(app_->run_until([&] { return ws().state().wizard.has_value(); }, 30)) << ws().state().message;
  ws().wizard_place(0);
  ASSERT_TRUE(app_->run_until([&] {
    return ws().state().wizard->decision.find("inner corners") != std::string::npos;
  }, 60)) << ws().state().wizard->decision;
  // The close waits on the worker for the frame it is searching: a wrong board's search of a
  // 5 MP frame takes seconds, and over 10 s on 2 cores shared with another window test.
  click("wizard_close");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().wizard; }, 30));

  click("wizard_open");
  ASSERT_TRUE(app_->run_until([&] { return ws().state().wizard.has_value(); }, 30)) << ws().state().message;
  EXPECT_EQ(ws().state().wizard->camera, "CCD-3");
  click("wizard_solve");  // too early: refused with the reason
  ASSERT_TRUE(app_->run_until([&] { return ws().state().message.find("needs at least 3") != std::string::npos; }, 30))
      << ws().state().message;
  click("wizard_auto");
  ASSERT_TRUE(app_->run_until([&] {
    const auto& w = ws().state().wizard;
    return w && !w->auto_place && w->views.size() >= 10;
  }, 300)) << ws().state().wizard->decision;
  app_->screenshot(artifact("gui_wizard_captured.png"));
  const std::size_t kept = ws().state().wizard->views.size();
  EXPECT_GE(kept, 12u);
  // No procedure while the wizard has the bench.
  ws().start_procedure(ws().state().procedures.front(), false);
  ASSERT_TRUE(app_->run_until([&] { return ws().state().message.find("wizard is open") != std::string::npos; }, 30))
      << ws().state().message;
  // Closed and opened again, the unfinished calibration resumes with its views.
  click("wizard_close");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().wizard; }, 30));
  click("wizard_open");
  ASSERT_TRUE(app_->run_until([&] { return ws().state().wizard.has_value(); }, 30)) << ws().state().message;
  EXPECT_EQ(ws().state().wizard->views.size(), kept);
  EXPECT_NE(ws().state().wizard->decision.find("resumed"), std::string::npos) << ws().state().wizard->decision;

  click("wizard_solve");
  auto solved = [&] {
    const auto& w = ws().state().wizard;
    return w && w->solve && !w->solving;
  };
  ASSERT_TRUE(app_->run_until(solved, 120));
  for (int round = 0; round < 5 && !ws().state().wizard->solve->ready; ++round) {
    ASSERT_FALSE(ws().state().wizard->solve->advice.empty()) << ws().state().wizard->solve->reason;
    const std::string before = ws().state().wizard->solve->options;
    click("wizard_advice:0");
    ASSERT_TRUE(app_->run_until([&] { return solved() && ws().state().wizard->solve->options != before; }, 120));
  }
  const assembly::WizardSolveShown r = *ws().state().wizard->solve;
  ASSERT_TRUE(r.ready) << r.reason;
  click("wizard_view:0");
  ASSERT_TRUE(app_->run_until([&] { return ws().state().wizard->selected_view == 0; }, 10));
  app_->screenshot(artifact("gui_wizard_solved.png"));

  click("wizard_save");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().wizard->saved.empty(); }, 30)) << ws().state().message;
  const calib::CalibrationSet set = calib::load_calibration_set(out_ / "calibration.yml");
  const auto& k = set.camera("CCD-3").intrinsics->intrinsics;
  Camera truth;
  ws().run_on_worker([&](assembly::WorkstationBench& b) {
    truth = dynamic_cast<const hw::SimulatedBench&>(b.bench()).world().true_camera("CCD-3");
  });
  std::printf("window: fx %.1f (truth %.1f), fy %.1f (%.1f), cx %.1f (%.1f), cy %.1f (%.1f), RMS %.3f px, %s\n", k.fx,
              truth.pinhole().fx, k.fy, truth.pinhole().fy, k.cx, truth.pinhole().cx, k.cy, truth.pinhole().cy, r.rms_px,
              r.options.c_str());
  // fx, fy: see tests/assembly/gl/intrinsics_wizard_test.cc for why 1 % and not 0.5 % here.
  EXPECT_NEAR(k.fx / truth.pinhole().fx, 1.0, 0.01);
  EXPECT_NEAR(k.fy / truth.pinhole().fy, 1.0, 0.01);
  EXPECT_TRUE(ws().feed("CCD-3").calibrated) << "the overlay draws through the new calibration";
  EXPECT_FALSE(std::filesystem::exists(out_ / "wizard" / "CCD-3_views.json")) << "a finished calibration is not resumed";

  // Step 2 in the same window: the virtual camera, from the intrinsics just saved.
  click("wizard_next");
  ASSERT_TRUE(app_->run_until([&] {
    const auto& v = ws().state().virtual_wizard;
    return v && v->have_frame;
  }, 60)) << ws().state().message;
  EXPECT_FALSE(ws().state().wizard) << "step 1 closed";
  click("virtual_find");
  ASSERT_TRUE(app_->run_until([&] { return ws().state().virtual_wizard->accepted >= 5; }, 60))
      << ws().state().virtual_wizard->message;
  // A pair by hand: click the rod's first silhouette in the view, then drag 4 px beside its image
  // edge; the pair snaps to the edge (tests/assembly/gl/virtual_camera_wizard_test.cc checks the
  // snap itself to 0.5 px on the block's top edge).
  const auto pairs = ws().state().virtual_wizard->pairs;
  std::size_t edge = 0;
  while (edge < pairs.size() && !(pairs[edge].found && pairs[edge].edge == "rod silhouette 1")) ++edge;
  ASSERT_LT(edge, pairs.size());
  const auto view = app_->window().rects().find("view:CCD-3");
  ASSERT_TRUE(view);
  const cv::Size sensor = ws().feed("CCD-3").sensor;
  const float fit = std::min((view->x1 - view->x0) / sensor.width, (view->y1 - view->y0) / sensor.height);
  auto screen = [&](const Eigen::Vector2d& px) {
    return std::pair<float, float>{view->cx() + fit * static_cast<float>(px.x() + 0.5 - sensor.width / 2.0),
                                   view->cy() + fit * static_cast<float>(px.y() + 0.5 - sensor.height / 2.0)};
  };
  const auto& e = pairs[edge];
  const auto [mx, my] = screen(0.5 * (e.predicted[0] + e.predicted[1]));
  app_->driver().click_at(mx, my);
  ASSERT_TRUE(app_->run_until([&] { return ws().state().virtual_wizard->picked_edge == static_cast<int>(edge); }, 20))
      << ws().state().virtual_wizard->message;
  const Eigen::Vector2d d = (e.image[1] - e.image[0]).normalized(), n(-d.y(), d.x());
  // Along its middle half: its ends meet the block's top edge and the rod's blurred end face.
  const auto [ax, ay] = screen(e.image[0] + 0.25 * (e.image[1] - e.image[0]) + 4.0 * n);
  const auto [bx, by] = screen(e.image[0] + 0.75 * (e.image[1] - e.image[0]) + 4.0 * n);
  app_->driver().drag(ax, ay, bx, by);
  ASSERT_TRUE(app_->run_until([&] { return ws().state().virtual_wizard->pairs[edge].manual; }, 20))
      << ws().state().message << " / " << ws().state().virtual_wizard->message;
  const auto made = ws().state().virtual_wizard->pairs[edge];
  const Line2d found = Line2d::through_points(e.image[0], e.image[1]);
  // On the same edge as the automatic pair, within the snap's 5 px. Along the rod's blurred
  // silhouette the two searches differ by 2-4 px (measured 2026-12-20; the automatic one's 160 px
  // of profiles against the snap's 10): not yet understood.
  const double mid = std::abs(found.signed_distance(0.5 * (made.image[0] + made.image[1])));
  std::printf("by hand: (%.1f, %.1f)-(%.1f, %.1f), its middle %.2f px from the automatic pair's line\n", made.image[0].x(),
              made.image[0].y(), made.image[1].x(), made.image[1].y(), mid);
  EXPECT_LT(std::abs(found.signed_distance(made.image[0])), 5.0);
  EXPECT_LT(std::abs(found.signed_distance(made.image[1])), 5.0);

  click("virtual_solve");
  ASSERT_TRUE(app_->run_until([&] { return ws().state().virtual_wizard->solve.has_value(); }, 60));
  const assembly::VirtualSolveShown v = *ws().state().virtual_wizard->solve;
  app_->screenshot(artifact("gui_wizard_virtual.png"));
  ASSERT_TRUE(v.ready) << v.reason;
  ASSERT_GE(v.stages.size(), 3u);
  ASSERT_TRUE(v.check_saved_px);
  std::printf("window, virtual camera: %d pairs, h %.2f px (held %.2f px); check points against the truth %.2f px saved "
              "(start %.2f, step-wise %.2f, held %.2f); %s\n",
              ws().state().virtual_wizard->accepted, v.stepwise_rms_px, v.held_rms_px, *v.check_saved_px, *v.check_before_px,
              *v.check_stepwise_px, *v.check_held_px, v.choice.c_str());
  // Issue 14's 0.5 px is met without the simulated defocus (tests/assembly/gl/virtual_camera_wizard_test.cc);
  // with it the blurred silhouettes sit 6-11 px out, and the calibration takes the overlay most of the way.
  EXPECT_LT(*v.check_saved_px, 0.12 * *v.check_before_px);
  click("virtual_save");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().virtual_wizard->saved.empty(); }, 30)) << ws().state().message;
  const calib::CalibrationSet with_virtual = calib::load_calibration_set(out_ / "calibration.yml");
  EXPECT_TRUE(with_virtual.camera("CCD-3").virtual_camera);
  EXPECT_TRUE(with_virtual.camera("CCD-3").intrinsics);
  // Closed and opened again: the saved virtual camera is where it starts.
  click("wizard_close");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().virtual_wizard; }, 10));
  click("virtual_open");
  ASSERT_TRUE(app_->run_until([&] { return ws().state().virtual_wizard.has_value(); }, 30)) << ws().state().message;
  EXPECT_NE(ws().state().virtual_wizard->start.find("virtual camera"), std::string::npos)
      << ws().state().virtual_wizard->start;
  click("wizard_close");
  ASSERT_TRUE(app_->run_until([&] { return !ws().state().virtual_wizard; }, 10));
}

}  // namespace
}  // namespace loupe::ui
