// `loupe run --out DIR [--procedure align000|peg002|all] [--seed S] [--bench FILE]`: the main job
// (issue 6 §4). On the simulated bench: calibrates the image Jacobians (the Jacobian calibration
// run), runs the procedure(s), and writes into DIR the session (bench file, calibration set, JSONL
// log, snapshot frames), report.html (per-stage error plots against the step as paper 000
// Fig. 13, each camera before and after as Fig. 14, a Table II-like table) and summary.json.
// Prints a summary (success, steps, final errors against the truth) and exits non-zero when a
// procedure fails.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/commands.h"
#include "assembly/align000_trial.h"
#include "assembly/report_data.h"
#include "assembly/session.h"
#include "assembly/session_replay.h"
#include "calib/calibration_set.h"
#include "core/error.h"
#include "core/units.h"
#include "hw/bench_config.h"

namespace loupe::app {
namespace {

struct RunArgs {
  std::filesystem::path out;
  std::string procedure = "all";
  std::uint64_t seed = 1;
  std::filesystem::path bench;
  std::string controller = "fast";
};

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

calib::CalibrationSet calibration_set_of(const assembly::JacobianCalibrationResult& r, const std::string& bench_name) {
  calib::CalibrationSet set;
  set.bench_name = bench_name;
  calib::ImageJacobiansEntry j;
  j.J1 = r.j1;
  j.J1_rms_residual_rad = r.j1_fit.rms_residual;
  j.J1_samples = r.j1_fit.samples_fitted;
  j.J2 = r.j2;
  j.J2_rms_residual_px = r.j2_fit.rms_residual;
  j.J2_samples = r.j2_fit.samples_fitted;
  j.J3 = r.j3;
  j.J3_rms_residual_px = r.j3_fit.rms_residual;
  j.J3_samples = r.j3_fit.samples_fitted;
  if (r.v2) j.V2 = *r.v2;
  if (r.v3) j.V3 = *r.v3;
  if (r.v2_prime) j.V2_prime = *r.v2_prime;
  if (r.v3_prime) j.V3_prime = *r.v3_prime;
  set.jacobians = j;
  return set;
}

// Paper 000's alignment: calibration, procedure, its part of the report. Returns its summary.
assembly::ProcedureSummary run_align000(const RunArgs& a, const hw::BenchConfig& base, assembly::RunReport& report) {
  const std::filesystem::path session_dir = a.out / "align000_session";
  assembly::Align000TrialOptions options;
  options.procedure = a.controller == "paper" ? assembly::Align000Options::paper() : assembly::Align000Options::fast();
  assembly::ProcedureSummary summary;
  summary.procedure = "align000";
  assembly::Align000Outcome outcome;
  {
    assembly::SessionOptions so;
    so.overwrite = true;
    assembly::Session session(session_dir, so);
    session.copy_bench_file(base.file);
    assembly::Align000Trial trial(base, a.seed, options, nullptr, &session);
    session.set_bench_clock([&trial] { return trial.bench().world().clock().now_s(); });
    // The clock dies with the trial: forget it first, whatever happens.
    struct ForgetClock {
      assembly::Session& s;
      ~ForgetClock() { s.set_bench_clock(nullptr); }
    } forget_clock{session};
    std::cerr << "align000: calibrating the image Jacobians on the simulated bench (seed " << a.seed << ")\n";
    if (trial.calibrate(outcome)) {
      const auto* cal = trial.calibration();
      const std::filesystem::path cal_file = a.out / "calibration.yml";
      calib::save_calibration_set(calibration_set_of(*cal, base.name), cal_file);
      session.copy_calibration_file(cal_file);
      // The procedure reads its Jacobians from the calibration set, as on a real bench.
      const calib::CalibrationSet set = calib::load_calibration_set(cal_file);
      std::cerr << "align000: running the alignment procedure\n";
      trial.align(assembly::Align000Calibration::from_set(set), outcome);
    }
    if (const auto* p = trial.procedure()) {
      std::map<std::string, std::vector<assembly::HtmlFigure>> by_camera;
      std::vector<std::string> order;
      for (const auto& s : p->snapshots()) {
        if (!by_camera.count(s.camera)) order.push_back(s.camera);
        by_camera[s.camera].push_back({s.image, s.camera + ", " + s.moment});
      }
      for (const auto& cam : order) report.snapshots.push_back({cam, by_camera[cam]});
    }
    session.close();
  }
  summary.success = outcome.success;
  summary.reason = outcome.reason;
  summary.stage_steps = {{"coarse", outcome.counts.coarse},
                         {"fine", outcome.counts.fine},
                         {"position", outcome.counts.position}};
  if (outcome.final_error) {
    const auto& e = *outcome.final_error;
    summary.final_errors = {{"dtheta_x_deg", rad_to_deg(e.rotation_rad.x())},
                            {"dtheta_y_deg", rad_to_deg(e.rotation_rad.y())},
                            {"dtheta_z_deg", rad_to_deg(e.rotation_rad.z())},
                            {"dx_um", 1000.0 * e.lateral_mm.x()},
                            {"dy_um", 1000.0 * e.lateral_mm.y()}};
  }
  summary.extra = outcome.to_json();
  summary.extra["control_steps"] = outcome.counts.control_steps;
  summary.extra["controller"] = a.controller;
  summary.extra["session"] = session_dir.string();

  const assembly::SessionLog log = assembly::read_session(session_dir);
  for (auto& plot : assembly::stage_plots_from_session(log, "align000")) report.plots.push_back(plot);
  for (auto& plot : report.plots) {
    if (plot.stage == "coarse orientation") {
      plot.thresholds.push_back({rad_to_deg(options.procedure.coarse_threshold_rad), "threshold"});
      plot.thresholds.push_back({-rad_to_deg(options.procedure.coarse_threshold_rad), ""});
    }
    if (plot.stage == "position") {
      plot.thresholds.push_back({1000.0 * options.procedure.position_threshold_mm, "threshold"});
      plot.thresholds.push_back({-1000.0 * options.procedure.position_threshold_mm, ""});
    }
  }
  report.notes.push_back(
      "align000 (paper 000, Fig. 10) on the simulated bench '" + base.name + "', seed " + std::to_string(a.seed) +
      ", controller '" + a.controller + "'. Steps are control cycles (one command, settle, grab, measure each); " +
      "a cycle whose images close one stage also serves the next. Final errors are the world's truth at the end of " +
      "position alignment, before the insertion: B's rotation relative to A about A's axes, and where B's axis " +
      "crosses A's top face.");

  std::cout << "align000: " << (outcome.success ? "succeeded" : "FAILED") << " in " << outcome.counts.control_steps
            << " control steps (coarse " << outcome.counts.coarse << ", fine " << outcome.counts.fine << ", position "
            << outcome.counts.position << "; " << outcome.procedure_steps << " procedure steps in all)\n";
  if (!outcome.success) std::cout << "  reason: " << outcome.reason << "\n";
  if (outcome.final_error) {
    const auto& e = *outcome.final_error;
    std::cout << "  final errors vs truth: orientation " << fixed(e.orientation_error_deg(), 4) << " deg (about X "
              << fixed(rad_to_deg(e.rotation_rad.x()), 4) << ", Y " << fixed(rad_to_deg(e.rotation_rad.y()), 4) << ", Z "
              << fixed(rad_to_deg(e.rotation_rad.z()), 4) << "), position " << fixed(e.position_error_um(), 2)
              << " um (X " << fixed(1000 * e.lateral_mm.x(), 2) << ", Y " << fixed(1000 * e.lateral_mm.y(), 2) << ")\n";
  }
  if (outcome.after_insertion) {
    std::cout << "  inserted: B's tip " << fixed(-1000 * outcome.after_insertion->gap_mm, 0) << " um inside A\n";
  }
  return summary;
}

void run(const RunArgs& a) {
  const std::filesystem::path bench_file = a.bench.empty() ? default_asset_dir() / "benches" / "paper000.json" : a.bench;
  if (a.procedure == "peg002") {
    throw Error("loupe run: --procedure peg002 is not part of this build yet (align000 is)");
  }
  std::filesystem::create_directories(a.out);
  assembly::RunReport report;
  report.title = "loupe run";
  const hw::BenchConfig base = hw::load_bench_config(bench_file);
  report.procedures.push_back(run_align000(a, base, report));
  if (a.procedure == "all") {
    report.notes.push_back("peg002 (paper 002) is not part of this build's `loupe run` yet: only align000 ran.");
    std::cout << "peg002: not run (not part of this build yet)\n";
  }
  assembly::write_run_report(a.out, report);
  std::cout << "report: " << (a.out / "report.html").string() << ", summary: " << (a.out / "summary.json").string()
            << "\n";
  for (const auto& p : report.procedures) {
    if (!p.success) throw CLI::RuntimeError("procedure " + p.procedure + " failed: " + p.reason, 1);
  }
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "The main job: calibrate and run the procedures on the simulated bench, "
                                            "write the session, report.html and summary.json");
  cmd->add_option("--out", args->out, "Output folder")->required();
  cmd->add_option("--procedure", args->procedure, "Which procedure: align000 (paper 000), peg002 (paper 002) or all")
      ->check(CLI::IsMember({"align000", "peg002", "all"}))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of the simulated bench (parts, cameras, noise, initial poses)")
      ->capture_default_str();
  cmd->add_option("--bench", args->bench, "Bench file (default: assets/benches/paper000.json)");
  cmd->add_option("--controller", args->controller,
                  "align000's controllers: fast (deadbeat, fine thresholds) or paper (Kp/Ki and thresholds of paper 000)")
      ->check(CLI::IsMember({"fast", "paper"}))
      ->capture_default_str();
  cmd->callback([args] { run(*args); });
}

}  // namespace loupe::app
