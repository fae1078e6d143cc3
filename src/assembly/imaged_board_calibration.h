#pragma once
// Step 1 of the calibration wizard as an operator does it on the simulated bench, without the
// window: the target holder places the bench's chessboard at each pose the wizard suggests, the
// camera images it (rendered, blurred, noisy, like every part), the wizard detects it and keeps the
// view (the operator's manual capture: the holder is still), and Zhang is solved with the wizard's
// advice applied one change at a time until the Calibrate light is green. This is how the peg002
// trial gets CCD-3's intrinsics: never from corners projected through the true camera.
#include <filesystem>
#include <string>
#include <vector>

#include "assembly/calibration_target.h"
#include "assembly/intrinsics_wizard.h"
#include "hw/bench_config.h"
#include "hw/simulated_bench.h"

namespace loupe::assembly {

// The target and the wizard's options for `nominal` (a pinhole camera as the bench knows it, at
// its zoom): the chessboard scaled to the camera's field, the focus range at CoC up to
// max_coc_px at its far corners, and the detection for its imaged square.
struct BoardCalibrationSetup {
  Camera nominal;
  FocusRange focus;
  CalibrationTarget target;
  IntrinsicsWizardOptions options;
};
// CoC up to 8 px at the board's far corners: sigma 2 px, still sharp enough for the capture rule
// (2.5 px), and twice the tilt of a 2 px limit. Throws loupe::Error for a telecentric camera or
// a model that cannot be read.
BoardCalibrationSetup board_calibration_setup(const hw::BenchConfig& config, const Camera& nominal,
                                              const std::filesystem::path& target_model, double max_coc_px = 8.0);

struct ImagedBoardCalibration {
  std::vector<calib::CalibrationView> views;  // the kept views
  IntrinsicsSolve solve;                      // the last solve, its options after the advice
  std::vector<std::string> applied_advice;    // each change made, in order
  std::vector<std::string> refused;           // "pose 4: <why>" for each pose not kept
};

// Places the target at every suggested pose in front of `camera` (its name on `bench`), keeps
// each view the board is found in, then solves (up to max_advice_rounds changes). The target is
// taken away afterwards, also on failure. Throws loupe::Error with the reason when fewer than 3
// views are kept or the light is still not green.
ImagedBoardCalibration calibrate_from_imaged_boards(hw::SimulatedBench& bench, const std::string& camera,
                                                    const BoardCalibrationSetup& setup, int max_advice_rounds = 5);

}  // namespace loupe::assembly
