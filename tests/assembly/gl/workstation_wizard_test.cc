// The calibration wizard's step 1 through the workstation model on paper 002's eye-to-hand
// CCD-1 (a 25 mm lens at 100 mm, where CCD-3 is the zoom microscope): the holder shows the bench's
// chessboard at every suggested pose (Auto), the solve runs on the wizard's thread, the advice is
// applied until the light is green, and the save lands in the calibration set; against the
// simulated camera's truth. CCD-3's run from the window is tests/ui/gui_test.cc's.
#include "assembly/workstation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "assembly/eventually.h"
#include "assembly/test_folders.h"
#include "calib/calibration_set.h"
#include "hw/simulated_bench.h"

namespace loupe::assembly {
namespace {

using testing::source_dir;

using loupe::testing::eventually;

// Step 1 on paper 002's eye-to-hand cameras through the workstation model: CCD-1 from above and
// CCD-2 from the side, both at 100 mm.
class WorkstationWizardEyeToHand : public ::testing::TestWithParam<std::string> {};

TEST_P(WorkstationWizardEyeToHand, IntrinsicsFromTheHeldBoardAgainstTheTruth) {
  const std::string camera = GetParam();
  const auto out = testing::fresh_dir("workstation_wizard_" + camera);
  std::filesystem::create_directories(out);
  WorkstationOptions o;
  o.bench.bench_file = source_dir() / "assets/benches/paper002.json";
  o.out_dir = out;
  o.default_view = {320, 268};
  o.calibration_target_model = source_dir() / "assets/models/chessboard.glb";
  Workstation ws(o);
  ASSERT_TRUE(eventually([&] { return ws.state().ready || !ws.state().error.empty(); }, 60)) << "bench not open";
  ws.open_wizard(camera);
  ASSERT_TRUE(eventually([&] { return ws.state().wizard.has_value(); }, 60)) << ws.state().message;
  std::printf("%s: %s\n", camera.c_str(), ws.state().wizard->board.c_str());
  ws.wizard_auto(true);
  ASSERT_TRUE(eventually([&] {
    const auto w = ws.state().wizard;
    return w && !w->auto_place && w->views.size() >= 10;
  }, 300)) << ws.state().wizard->decision;
  auto solved = [&] {
    const auto w = ws.state().wizard;
    return w && w->solve && !w->solving;
  };
  ws.wizard_solve();
  ASSERT_TRUE(eventually(solved, 120)) << ws.state().message;
  for (int round = 0; round < 5 && !ws.state().wizard->solve->ready; ++round) {
    ASSERT_FALSE(ws.state().wizard->solve->advice.empty()) << ws.state().wizard->solve->reason;
    const std::string before = ws.state().wizard->solve->options;
    ws.wizard_apply_advice(0);
    ASSERT_TRUE(eventually([&] { return solved() && ws.state().wizard->solve->options != before; }, 120));
  }
  const WizardSolveShown r = *ws.state().wizard->solve;
  ASSERT_TRUE(r.ready) << r.reason;
  Camera truth;
  ws.run_on_worker([&](WorkstationBench& b) {
    truth = dynamic_cast<const hw::SimulatedBench&>(b.bench()).world().true_camera(camera);
  });
  std::printf("%s: %zu views, fx %.1f (truth %.1f, %+.2f %%), fy %.1f (%.1f, %+.2f %%), cx %.1f +- %.1f (%.1f), "
              "cy %.1f +- %.1f (%.1f), RMS %.3f px, %s\n",
              camera.c_str(), ws.state().wizard->views.size(), r.fx, truth.pinhole().fx, 100 * (r.fx / truth.pinhole().fx - 1), r.fy,
              truth.pinhole().fy, 100 * (r.fy / truth.pinhole().fy - 1), r.cx, r.sd_cx, truth.pinhole().cx, r.cy, r.sd_cy,
              truth.pinhole().cy, r.rms_px, r.options.c_str());
  // Measured (seed 1): fx, fy -0.03 %, cx 0.8 px and cy 2.6 px off. At 100 mm the depth of field
  // lets the board tilt enough for issue 14's 0.5 %, which CCD-3's (60 mm, 3 um/px) does not.
  EXPECT_NEAR(r.fx / truth.pinhole().fx, 1.0, 0.005);
  EXPECT_NEAR(r.fy / truth.pinhole().fy, 1.0, 0.005);
  EXPECT_LT(std::abs(r.cx - truth.pinhole().cx), 1.96 * r.sd_cx + 0.5);
  EXPECT_LT(std::abs(r.cy - truth.pinhole().cy), 1.96 * r.sd_cy + 0.5);
  ws.wizard_save();
  ASSERT_TRUE(eventually([&] { return !ws.state().wizard->saved.empty(); }, 30)) << ws.state().message;
  EXPECT_TRUE(calib::load_calibration_set(out / "calibration.yml").camera(camera).intrinsics);
  EXPECT_TRUE(ws.feed(camera).calibrated);
  std::filesystem::remove_all(out);
}

INSTANTIATE_TEST_SUITE_P(Paper002, WorkstationWizardEyeToHand, ::testing::Values("CCD-1", "CCD-2"),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           return i.param == "CCD-1" ? std::string("Ccd1") : std::string("Ccd2");
                         });

}  // namespace
}  // namespace loupe::assembly
