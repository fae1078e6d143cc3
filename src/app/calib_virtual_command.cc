// `loupe calib virtual`: paper 002's step-wise nonlinear line-based virtual-camera calibration
// (§III.B, eqs 9-12) from a pairs file and the step-1 intrinsics YAML; writes the result JSON
// (cam_from_world, K, psi, residual_px, stages, h per endpoint, covariance, check points).
#include <iostream>
#include <memory>

#include "app/commands.h"
#include "calib/intrinsics_file.h"
#include "calib/line_pairs.h"
#include "calib/virtual_calibration.h"
#include "calib/virtual_calibration_io.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::app {
namespace {

struct CalibVirtualArgs {
  std::string pairs, intrinsics, init, out;
  bool refine_full = false;
  bool fix_skew = false;
  double sigma_px = 0.15;
  int max_iterations = 100;
};

void run_calib_virtual(const CalibVirtualArgs& a) {
  const calib::LinePairSet pairs = calib::load_line_pairs(a.pairs);
  const calib::IntrinsicsFile intrinsics = calib::load_intrinsics_yaml(a.intrinsics);
  std::optional<calib::VirtualPsi> start;
  if (!a.init.empty()) {
    const JsonDocument doc(a.init);
    start = calib::virtual_start_from_json(doc.root());
  }
  calib::VirtualCalibrationOptions options;
  options.endpoint_sigma_px = a.sigma_px;
  options.refine_full = a.refine_full;
  options.estimate_skew = !a.fix_skew;
  options.solver.max_iterations = a.max_iterations;
  calib::VirtualCalibrationResult result;
  try {
    result = calib::calibrate_virtual_camera(pairs, intrinsics.intrinsics, start, options);
  } catch (const Error& e) {
    throw Error(a.pairs + ": " + e.what());
  }
  nlohmann::json j = calib::virtual_calibration_to_json(result);
  j["pairs_file"] = a.pairs;
  j["intrinsics_file"] = a.intrinsics;
  // The intrinsics file's image size is optional: copied when it has one.
  if (intrinsics.image_width && intrinsics.image_height) {
    j["image_width"] = *intrinsics.image_width;
    j["image_height"] = *intrinsics.image_height;
  }
  j["endpoint_sigma_px"] = a.sigma_px;
  write_file_atomically(a.out, j.dump(1) + "\n");
  for (const auto& s : result.stages) {
    std::cout << "stage " << s.name << ": " << s.iterations << " iterations, rms h " << s.rms_before_px << " -> "
              << s.rms_after_px << " px" << (s.converged ? "" : " (not converged: " + s.stop_reason + ")") << '\n';
  }
  std::cout << "residual_px " << result.residual_px;
  if (result.check_point_error_px) std::cout << ", check points: average error " << *result.check_point_error_px << " px";
  std::cout << '\n' << "wrote " << a.out << '\n';
}

}  // namespace

void add_calib_virtual_command(CLI::App& app) {
  CLI::App& group = command_group(app, "calib", "Calibration");
  CLI::App* cmd = group.add_subcommand(
      "virtual", "Step-wise nonlinear line-based virtual-camera calibration (paper 002, eqs 9-12) from line pairs");
  auto a = std::make_shared<CalibVirtualArgs>();
  cmd->add_option("--pairs", a->pairs,
                  "Line pairs JSON: {\"pairs\": [{\"image\": [[u1,v1],[u2,v2]], \"model\": [[x1,y1,z1],[x2,y2,z2]]}, "
                  "...], \"check_points\": [{\"image\": [u,v], \"model\": [x,y,z]}, ...]} (px, mm)")
      ->required();
  cmd->add_option("--intrinsics", a->intrinsics, "Step-1 intrinsics YAML (loupe calib intrinsics); (u0, v0) stay fixed")
      ->required();
  cmd->add_option("--init", a->init,
                  "Start JSON: {\"psi\": {...}} or {\"cam_from_world\": 4x4, \"K\": 3x3} (default: the linear "
                  "initialisation alone)");
  cmd->add_flag("--refine-full", a->refine_full, "Then refine the full 6-DOF pose and K (principal point included)");
  cmd->add_flag("--fix-skew", a->fix_skew, "Hold the skew s at its start value");
  cmd->add_option("--sigma-px", a->sigma_px, "Endpoint noise sigma (px): the weights W = I / sigma^2")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-iterations", a->max_iterations, "Gauss-Newton iterations per stage at most")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", a->out, "Output JSON")->required();
  cmd->callback([a] { run_calib_virtual(*a); });
}

}  // namespace loupe::app
