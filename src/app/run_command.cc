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
#include "app/run_hardware.h"
#include "assembly/align000_trial.h"
#include "assembly/peg002_trial.h"
#include "assembly/report_data.h"
#include "assembly/session.h"
#include "assembly/session_replay.h"
#include "calib/calibration_set.h"
#include "core/error.h"
#include "core/units.h"
#include "hw/bench_config.h"
#include "hw/simulated_bench.h"

namespace loupe::app {
namespace {

struct RunArgs {
  std::filesystem::path out;
  std::string procedure = "all";
  std::uint64_t seed = 1;
  std::filesystem::path bench;
  std::string controller = "fast";
  double um_per_px = 3.0;  // peg002: CCD-3's resolution
  std::filesystem::path calibration;  // a hardware bench's calibration set
  bool simulate = false;
  bool serial_stages = false;  // hardware in the loop: the stages over the SHOT serial driver
};

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

calib::CalibrationSet calibration_set_of(const assembly::JacobianCalibrationResult& r, const std::string& bench_name) {
  calib::CalibrationSet set;
  set.bench_name = bench_name;
  set.jacobians = assembly::jacobians_entry(r);
  return set;
}

// Says which pseudo-terminals the stages answer on (hardware in the loop), and returns the
// report's words for it ("" on the plain simulated bench).
std::string say_serial_stages(hw::SimulatedBench& bench, const std::string& procedure) {
  const hw::SerialStages* serial = bench.serial_stages();
  if (serial == nullptr) return "";
  std::string ports;
  for (const auto& [port, axes] : serial->ports()) {
    std::string names;
    for (const auto& a : axes) names += (names.empty() ? "" : ", ") + a;
    ports += (ports.empty() ? "" : "; ") + port + " (" + names + ")";
  }
  std::cerr << procedure << ": stages over the SHOT serial driver: " << ports << "\n";
  return " Every stage ran over loupe's SHOT serial driver to simulated SHOT controllers on pseudo-terminals "
         "(hardware in the loop).";
}

// Paper 000's alignment: calibration, procedure, its part of the report. Returns its summary.
assembly::ProcedureSummary run_align000(const RunArgs& a, const hw::BenchConfig& base, assembly::RunReport& report) {
  const std::filesystem::path session_dir = a.out / "align000_session";
  assembly::Align000TrialOptions options;
  options.procedure = a.controller == "paper" ? assembly::Align000Options::paper() : assembly::Align000Options::fast();
  assembly::ProcedureSummary summary;
  summary.procedure = "align000";
  assembly::Align000Outcome outcome;
  std::string serial_note;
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
    serial_note = say_serial_stages(trial.bench(), "align000");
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
      "crosses A's top face." + serial_note);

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

// Paper 002's peg-in-hole: the procedure (its own intrinsics and virtual calibration in phase 3),
// its part of the report. Returns its summary.
assembly::ProcedureSummary run_peg002(const RunArgs& a, const hw::BenchConfig& base, assembly::RunReport& report) {
  const std::filesystem::path session_dir = a.out / "peg002_session";
  assembly::Peg002TrialOptions options;
  options.um_per_px = a.um_per_px;
  options.calibration_target_model = default_asset_dir() / "models" / "chessboard.glb";
  options.check();
  assembly::ProcedureSummary summary;
  summary.procedure = "peg002";
  assembly::Peg002Outcome outcome;
  std::string serial_note;
  {
    assembly::SessionOptions so;
    so.overwrite = true;
    assembly::Session session(session_dir, so);
    session.copy_bench_file(base.file);
    assembly::Peg002Trial trial(base, a.seed, options, nullptr, &session);
    session.set_bench_clock([&trial] { return trial.bench().world().clock().now_s(); });
    struct ForgetClock {
      assembly::Session& s;
      ~ForgetClock() { s.set_bench_clock(nullptr); }
    } forget_clock{session};
    serial_note = say_serial_stages(trial.bench(), "peg002");
    std::cerr << "peg002: running the peg-in-hole procedure on the simulated bench (seed " << a.seed << ", CCD-3 at "
              << a.um_per_px << " um/px)\n";
    outcome = trial.run();
    session.close();
  }
  summary.success = outcome.success;
  summary.reason = outcome.reason;
  summary.stage_steps = {{"align X", outcome.counts.align_x}, {"align Z", outcome.counts.align_z}};
  if (outcome.at_insertion) {
    summary.final_errors.push_back({"lateral_error_um", 1000 * outcome.at_insertion->lateral_mm()});
    summary.final_errors.push_back({"dx_um", 1000 * outcome.at_insertion->tip_in_hole_mm.x()});
    summary.final_errors.push_back({"dz_um", 1000 * outcome.at_insertion->tip_in_hole_mm.z()});
  }
  if (outcome.registration_error_px) summary.final_errors.push_back({"registration_error_px", *outcome.registration_error_px});
  summary.extra = outcome.to_json();
  summary.extra["session"] = session_dir.string();
  const assembly::SessionLog log = assembly::read_session(session_dir);
  for (auto& plot : assembly::stage_plots_from_session(log, "peg002")) report.plots.push_back(plot);
  report.notes.push_back("peg002 (paper 002, §II.B, §VI) on the simulated bench '" + base.name + "', seed " +
                         std::to_string(a.seed) + ", CCD-3 at " + fixed(a.um_per_px, 1) +
                         " um/px. Errors are the hole centre minus the peg's tip (world X, Z); the final ones are the "
                         "world's truth when the insertion started: the tip against the hole axis." + serial_note);
  std::cout << "peg002: " << (outcome.success ? "inserted" : "FAILED") << " (align X " << outcome.counts.align_x
            << ", align Z " << outcome.counts.align_z << " cycles; " << outcome.procedure_steps << " procedure steps)\n";
  if (!outcome.success) std::cout << "  reason: " << outcome.reason << "\n";
  if (outcome.at_insertion) {
    std::cout << "  lateral error at insertion vs truth: " << fixed(1000 * outcome.at_insertion->lateral_mm(), 2) << " um\n";
  }
  if (outcome.registration_error_px) {
    std::cout << "  registration error vs truth: " << fixed(*outcome.registration_error_px, 2) << " px\n";
  }
  if (outcome.intrinsics_fx_error_pct && outcome.intrinsics_principal_point_error_px) {
    std::cout << "  CCD-3 intrinsics (Zhang on imaged chessboard views; " << outcome.intrinsics_flags
              << ") vs truth: fx " << (*outcome.intrinsics_fx_error_pct >= 0 ? "+" : "")
              << fixed(*outcome.intrinsics_fx_error_pct, 2) << " %, principal point "
              << fixed(*outcome.intrinsics_principal_point_error_px, 1) << " px\n";
  }
  return summary;
}

// The bench file as the simulated run uses it.
hw::BenchConfig simulated_bench(const RunArgs& a, const std::filesystem::path& file) {
  hw::BenchConfig c = hw::load_bench_config(file);
  c.serial_stages = a.serial_stages;
  return c;
}

void run(const RunArgs& a) {
  // A bench file with a hardware section runs on the real drivers (unless --simulate).
  if (!a.bench.empty() && !a.simulate && hw::load_bench_config(a.bench).hardware) {
    assembly::WorkstationBenchOptions o;
    o.bench_file = a.bench;
    o.calibration_file = a.calibration;
    o.seed = a.seed;
    o.procedure = a.procedure == "all" ? "" : a.procedure;
    if (!run_on_hardware(o, a.out)) throw CLI::RuntimeError("the procedure failed on the hardware bench", 1);
    return;
  }
  const std::filesystem::path bench_file = a.bench.empty() ? default_asset_dir() / "benches" / "paper000.json" : a.bench;
  std::filesystem::create_directories(a.out);
  assembly::RunReport report;
  report.title = "loupe run";
  if (a.procedure == "peg002") {
    const std::filesystem::path peg_file = a.bench.empty() ? default_asset_dir() / "benches" / "paper002.json" : a.bench;
    report.procedures.push_back(run_peg002(a, simulated_bench(a, peg_file), report));
  } else {
    const hw::BenchConfig base = simulated_bench(a, bench_file);
    report.procedures.push_back(run_align000(a, base, report));
  }
  if (a.procedure == "all") {
    // --bench is align000's; peg002 runs on paper 002's bench.
    const auto peg_file = default_asset_dir() / "benches" / "paper002.json";
    report.procedures.push_back(run_peg002(a, simulated_bench(a, peg_file), report));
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
  CLI::App* cmd = app.add_subcommand("run", "Calibrate and run the procedures on the simulated bench (or a bench file), "
                                            "write the sessions, report.html and summary.json");
  cmd->add_option("--out", args->out, "Output folder")->required();
  cmd->add_option("--procedure", args->procedure, "Which procedure: align000 (paper 000), peg002 (paper 002) or all")
      ->check(CLI::IsMember({"align000", "peg002", "all"}))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of the simulated bench (parts, cameras, noise, initial poses)")
      ->capture_default_str();
  cmd->add_option("--bench", args->bench,
                  "Bench file (default: assets/benches/paper000.json; paper002.json for --procedure peg002)");
  cmd->add_option("--um-per-px", args->um_per_px, "peg002: CCD-3's resolution (3 to 5 um/px, its zoom range)")
      ->check(CLI::Range(3.0, 5.0))
      ->capture_default_str();
  cmd->add_option("--controller", args->controller,
                  "align000's controllers: fast (deadbeat, fine thresholds) or paper (Kp/Ki and thresholds of paper 000)")
      ->check(CLI::IsMember({"fast", "paper"}))
      ->capture_default_str();
  cmd->add_option("--calibration", args->calibration,
                  "A hardware bench's calibration set (the Jacobians for align000, CCD-3's intrinsics for peg002)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--simulate", args->simulate, "Simulate the bench even when its file has a hardware section");
  cmd->add_flag("--serial-stages", args->serial_stages,
                "Hardware in the loop: every stage of the simulated bench over the real SHOT serial driver, to "
                "simulated SHOT controllers on pseudo-terminals");
  cmd->callback([args] { run(*args); });
}

}  // namespace loupe::app
