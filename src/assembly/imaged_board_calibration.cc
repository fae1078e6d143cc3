#include "assembly/imaged_board_calibration.h"

#include "core/error.h"

namespace loupe::assembly {

BoardCalibrationSetup board_calibration_setup(const hw::BenchConfig& config, const Camera& nominal,
                                              const std::filesystem::path& target_model, double max_coc_px) {
  if (!nominal.is_pinhole()) {
    throw Error("calibration wizard: camera '" + nominal.name + "' is telecentric; Zhang's method is for pinhole cameras");
  }
  if (target_model.empty()) throw Error("calibration wizard: no chessboard model given (assets/models/chessboard.glb)");
  BoardCalibrationSetup s;
  s.nominal = nominal;
  s.focus = camera_focus_range(config, nominal, max_coc_px);
  s.target = chessboard_target(target_model, chessboard_square_for(nominal, s.focus.focus_mm));
  s.options.board = s.target.spec;
  s.options.detection = wizard_detection_options(s.target.spec.square_mm * nominal.pinhole().fx / s.focus.focus_mm);
  return s;
}

ImagedBoardCalibration calibrate_from_imaged_boards(hw::SimulatedBench& bench, const std::string& camera,
                                                    const BoardCalibrationSetup& setup, int max_advice_rounds) {
  ImagedBoardCalibration out;
  IntrinsicsWizard wizard(camera, cv::Size(setup.nominal.width, setup.nominal.height), setup.options);
  {
    SimulatedTargetHolder holder(bench, setup.target);
    const std::vector<Eigen::Isometry3d> poses = suggested_target_poses(setup.nominal, setup.focus, setup.target);
    for (std::size_t i = 0; i < poses.size(); ++i) {
      holder.place(camera, poses[i]);
      bench.wait(0.1);  // the holder settles; the next frame is exposed with the board still
      const WizardFrame f = wizard.feed(bench.camera(camera).grab(), /*force=*/true);
      if (!f.captured) out.refused.push_back("pose " + std::to_string(i + 1) + ": " + f.decision.message);
    }
  }
  for (const WizardView& v : wizard.views()) out.views.push_back(v.view);
  if (out.views.size() < 3) {
    std::string why = "calibration from imaged boards: " + std::to_string(out.views.size()) + " of the suggested views kept";
    for (const std::string& r : out.refused) why += "; " + r;
    throw Error(why);
  }
  out.solve = wizard.solve();
  for (int round = 0; round < max_advice_rounds && !out.solve.quality.ready && !out.solve.advice.empty(); ++round) {
    out.applied_advice.push_back(out.solve.advice.front().change);
    wizard.set_solve_options(out.solve.advice.front().options);
    out.solve = wizard.solve();
  }
  if (!out.solve.quality.ready) {
    throw Error("calibration from imaged boards: " + std::to_string(out.views.size()) + " views, not good enough (" +
                out.solve.quality.reason + ")");
  }
  return out;
}

}  // namespace loupe::assembly
