// `loupe calib jacobians`: paper 000's image Jacobians J1, J2, J3 and the optical axes, calibrated
// on a bench (the simulated one by default) by commanding stage increments through the motion
// layer and measuring B's line features (assembly/jacobian_calibration_run.h), then the §V.B
// validation. Writes OpenCV FileStorage YAML, atomically. (calib/calibration_set.h, the shared
// calibration-set file, did not exist when this was written: the keys are written here.)
#include <Eigen/Core>
#include <ctime>
#include <iostream>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "app/commands.h"
#include "assembly/jacobian_calibration_run.h"
#include "core/error.h"
#include "core/json_reader.h"
#include "core/progress.h"
#include "core/units.h"
#include "hw/bench_config.h"

namespace loupe::app {
namespace {

struct JacobianArgs {
  std::string bench, out;
  bool simulate = false, hardware = false, no_validate = false;
  int moves_per_direction = 3;
  double rotation_step_deg = 0.5, translation_step_um = 100.0;
};

template <typename M>
cv::Mat to_cv(const M& m) {
  cv::Mat out;
  cv::eigen2cv(Eigen::MatrixXd(m), out);
  return out;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string yaml_of(const assembly::JacobianCalibrationResult& r, const hw::BenchConfig& config, bool simulated) {
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "format" << "loupe image jacobians" << "version" << 1;
  fs << "calibration_time" << utc_now();
  fs << "bench" << config.name << "bench_file" << config.file.string() << "simulated" << simulated;
  fs << "rotation_axes" << "[";
  for (const auto& a : r.rotation_axes) fs << a;
  fs << "]" << "translation_axes" << "[";
  for (const auto& a : r.translation_axes) fs << a;
  fs << "]";
  // J1 is dimensionless (image angle per platform angle: rad/rad = deg/deg).
  fs << "J1" << to_cv(r.j1);
  fs << "J2_px_per_mm" << to_cv(r.j2) << "J3_px_per_mm" << to_cv(r.j3);
  fs << "J1_rms_residual_deg" << rad_to_deg(r.j1_fit.rms_residual);
  fs << "J2_rms_residual_px" << r.j2_fit.rms_residual << "J3_rms_residual_px" << r.j3_fit.rms_residual;
  fs << "J1_samples" << r.j1_fit.samples_fitted << "J2_samples" << r.j2_fit.samples_fitted << "J3_samples"
     << r.j3_fit.samples_fitted;
  fs << "J1_condition_number" << r.j1_fit.condition_number << "J3_condition_number" << r.j3_fit.condition_number;
  fs << "backlash_rotation_deg" << to_cv(r.backlash_rotation_rad * (180.0 / kPi));
  fs << "backlash_translation_um" << to_cv(r.backlash_translation_mm * 1000.0);
  if (r.v2 && r.v3) {
    fs << "V2" << to_cv(*r.v2) << "V3" << to_cv(*r.v3);
    fs << "V2_prime" << to_cv(*r.v2_prime) << "V3_prime" << to_cv(*r.v3_prime);
  } else {
    fs << "optical_axes_missing" << r.optical_axis_note;
  }
  if (r.rotation_check) {
    fs << "validation_rotation" << "{";
    fs << "axis" << r.rotation_axes[0] << "commanded_deg" << rad_to_deg(r.rotation_check->commanded);
    fs << "measured_image_deg" << to_cv(r.rotation_check->feature_change * (180.0 / kPi));
    fs << "recovered_deg" << to_cv(r.rotation_check->recovered * (180.0 / kPi)) << "}";
  }
  if (r.translation_check) {
    fs << "validation_translation" << "{";
    fs << "axis" << r.translation_axes[0] << "commanded_um" << mm_to_um(r.translation_check->commanded);
    fs << "measured_px" << to_cv(r.translation_check->feature_change);
    fs << "recovered_um" << to_cv(r.translation_check->recovered * 1000.0) << "}";
  }
  fs << "moves" << r.moves << "frames" << r.frames;
  fs << "lines_not_found" << "[";
  for (const auto& l : r.lines_not_found) fs << l;
  fs << "]";
  return fs.releaseAndGetString();
}

}  // namespace

void add_calib_jacobians_command(CLI::App& app) {
  auto a = std::make_shared<JacobianArgs>();
  CLI::App& group = command_group(app, "calib", "Calibration");
  CLI::App* cmd = group.add_subcommand(
      "jacobians", "Image Jacobians J1, J2, J3 and optical axes from stage moves (paper 000, eqs 1-5, V.B)");
  cmd->add_option("--bench", a->bench, "Bench file (assets/benches/paper000.json)")->required();
  cmd->add_option("--out", a->out, "Calibration YAML (OpenCV FileStorage)")->required();
  auto* sim = cmd->add_flag("--simulate", a->simulate, "The simulated bench (the default)");
  cmd->add_flag("--hardware", a->hardware, "The bench file's hardware section")->excludes(sim);
  cmd->add_option("--moves-per-direction", a->moves_per_direction, "Moves per axis and direction (>= 2)");
  cmd->add_option("--rotation-step-deg", a->rotation_step_deg, "Platform step (deg)");
  cmd->add_option("--translation-step-um", a->translation_step_um, "Manipulator step (um)");
  cmd->add_flag("--no-validate", a->no_validate, "Skip the V.B check (1 deg about X, 150 um along X)");
  cmd->callback([a] {
    const hw::BenchConfig config = hw::load_bench_config(a->bench);
    if (a->hardware && !config.hardware) {
      throw Error(a->bench + ": --hardware: the bench file has no \"hardware\" section");
    }
    assembly::JacobianCalibrationOptions options;
    options.moves_per_direction = a->moves_per_direction;
    options.rotation_step_rad = deg_to_rad(a->rotation_step_deg);
    options.translation_step_mm = um_to_mm(a->translation_step_um);
    options.validate = !a->no_validate;
    options.check();  // before the bench opens
    const auto bench = hw::open_bench(config, /*simulate=*/!a->hardware);
    assembly::JacobianCalibrationRun run(*bench, config, options);
    ProgressBar bar("jacobian calibration", run.total_measurements());
    int shown = 0;
    while (!assembly::is_finished(run.state())) {
      run.step();
      if (run.measurements_done() > shown) {
        bar.advance(run.measurements_done() - shown, run.stage());
        shown = run.measurements_done();
      }
    }
    bar.finish();
    if (run.state() != assembly::ProcedureState::kSucceeded) {
      throw Error("calib jacobians: " + run.reason());
    }
    const auto& r = run.result();
    write_file_atomically(a->out, yaml_of(r, config, bench->simulated()));
    std::cout << "J1 (deg/deg):\n" << r.j1 << "\nJ2 (px/um):\n" << r.j2 / 1000.0 << "\nJ3 (px/um):\n"
              << r.j3 / 1000.0 << "\nrms residuals: J1 " << rad_to_deg(r.j1_fit.rms_residual) << " deg, J2 "
              << r.j2_fit.rms_residual << " px, J3 " << r.j3_fit.rms_residual << " px\n";
    if (r.rotation_check) {
      std::cout << "V.B: " << rad_to_deg(r.rotation_check->commanded) << " deg about " << r.rotation_axes[0]
                << " recovered as " << (r.rotation_check->recovered * (180.0 / kPi)).transpose() << " deg\n";
    }
    if (r.translation_check) {
      std::cout << "V.B: " << mm_to_um(r.translation_check->commanded) << " um along " << r.translation_axes[0]
                << " recovered as " << (r.translation_check->recovered * 1000.0).transpose() << " um\n";
    }
    if (!r.lines_not_found.empty()) std::cout << r.lines_not_found.size() << " line searches failed (listed in the file)\n";
    std::cout << a->out << '\n';
  });
}

}  // namespace loupe::app
