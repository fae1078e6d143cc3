// `loupe trials --procedure align000 --n N --seed S [--bench FILE] --out DIR`: Monte-Carlo trials
// (issue 6 §5) of paper 000's alignment on one simulated bench as made (the seed's cameras and
// stages, its Jacobians calibrated once) with randomised parts, initial poses and noise per trial
// (assembly/align000_trial.h), with a progress
// bar; writes DIR/summary.json (n, success_rate, orientation_error_deg {p50, p95, max},
// position_error_um {p50, p95, max}, steps {p50, max}, all against the truth) and DIR/report.html.
// --jobs N runs N trials at once, each worker thread with its own EGL context.
#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include "app/commands.h"
#include "assembly/align000_trial.h"
#include "assembly/peg002_trial.h"
#include "assembly/monte_carlo.h"
#include "assembly/trial_statistics.h"
#include "core/error.h"
#include "hw/bench_config.h"
#include "render/egl_context.h"

namespace loupe::app {
namespace {

struct TrialsArgs {
  std::string procedure = "align000";
  int n = 100;
  std::uint64_t seed = 1;
  std::filesystem::path bench;
  std::filesystem::path out;
  std::string controller = "fast";
  double rotation_sigma_deg = 0.05;
  double position_sigma_um = 15.0;
  bool quiet = false;
  double um_per_px = 3.0;  // peg002: CCD-3's resolution
  int jobs = 1;
};

// Each worker thread renders through an OpenGL context of its own (a context is current on one
// thread at a time).
GlContext& worker_context() {
  thread_local std::unique_ptr<EglContext> context;
  if (!context) context = EglContext::create();
  return *context;
}

void run_align000_trials(const TrialsArgs& a) {
  const std::filesystem::path bench_file = a.bench.empty() ? default_asset_dir() / "benches" / "paper000.json" : a.bench;
  const hw::BenchConfig base = hw::load_bench_config(bench_file);
  assembly::Align000TrialOptions options;
  options.procedure = a.controller == "paper" ? assembly::Align000Options::paper() : assembly::Align000Options::fast();
  options.procedure.keep_snapshots = false;
  options.procedure.save_snapshot_frames = false;
  options.initial_rotation_sigma_deg = a.rotation_sigma_deg;
  options.initial_position_sigma_mm = a.position_sigma_um / 1000.0;
  // One bench as made (the master seed's cameras and stages), calibrated once as a lab would;
  // each trial has its own parts, initial poses and noise.
  options.bench_seed = a.seed;
  options.check();
  if (!a.quiet) std::cout << "align000: calibrating the Jacobians on the bench of seed " << a.seed << " ..." << std::endl;
  assembly::Align000Calibration calibration;
  {
    assembly::Align000Trial first(base, a.seed, options, &worker_context());
    assembly::Align000Outcome outcome;
    if (!first.calibrate(outcome)) throw Error("align000 trials: " + outcome.reason);
    calibration = assembly::Align000Calibration::from_run(*first.calibration());
  }

  assembly::MonteCarloOptions mc;
  mc.trials = a.n;
  mc.master_seed = a.seed;
  mc.progress_label = "align000 trials";
  mc.jobs = a.jobs;
  // One line per trial as it ends (the bar alone says nothing of why a trial failed).
  mc.on_trial = [&](const assembly::TrialRecord& r) {
    if (a.quiet) return;
    auto value = [&](const char* k) { return r.scalars.count(k) ? r.scalars.at(k) : std::nan(""); };
    std::cerr << "\ntrial " << r.index << " (seed " << r.seed << "): " << (r.success ? "inserted" : "FAILED: " + r.failure_reason)
              << "; orientation " << value("orientation_error_deg") << " deg, position " << value("position_error_um")
              << " um, steps " << value("steps") << "\n";
  };
  mc.show_progress = !a.quiet;
  const auto trials = assembly::run_monte_carlo(
      [&](int index, std::uint64_t seed) {
        assembly::Align000Trial trial(base, seed, options, &worker_context());
        assembly::Align000Outcome outcome;
        try {
          trial.align(calibration, outcome);
        } catch (const std::exception& e) {
          outcome.success = false;
          outcome.reason = std::string("exception: ") + e.what();
        }
        return assembly::to_trial_record(outcome, index);
      },
      mc);

  assembly::TrialSummaryOptions so;
  so.title = "align000: Monte-Carlo trials of paper 000's alignment";
  so.procedure = "align000";
  so.fields = assembly::align000_summary_fields();
  auto field = [](const std::string& scalar, std::vector<std::string> stats, const std::string& label) {
    assembly::SummaryField f;
    f.scalar = scalar;
    f.stats = std::move(stats);
    f.label = label;
    return f;
  };
  so.fields.push_back(field("lateral_distance_um", {"p50", "p95", "max"}, "lateral distance of the axes (um)"));
  so.fields.push_back(field("coarse_steps", {"p50", "max"}, "coarse orientation steps"));
  so.fields.push_back(field("fine_steps", {"p50", "max"}, "fine orientation steps"));
  so.fields.push_back(field("position_steps", {"p50", "max"}, "position steps"));
  so.min_success_rate = 1.0;
  so.extra = {{"seed", a.seed},
              {"bench", bench_file.string()},
              {"calibration", "the Jacobians calibrated once, on the bench as made by the seed; each trial its own parts, "
                              "initial poses and noise"},
              {"frames_per_cycle", options.procedure.frames_per_cycle},
              {"controller", a.controller},
              {"initial_rotation_sigma_deg", a.rotation_sigma_deg},
              {"initial_position_sigma_um", a.position_sigma_um},
              {"definitions",
               {{"orientation_error_deg", "max over A's X, Y, Z of |B's rotation relative to A| (truth), end of position alignment"},
                {"position_error_um", "max over A's X, Y of where B's axis crosses A's top face (truth)"},
                {"steps", "control cycles of coarse + fine orientation + position alignment"}}}};
  assembly::write_trials_report(a.out, trials, so);
  const nlohmann::json s = assembly::trial_summary_json(trials, so);
  std::cout << "align000: " << trials.size() << " trials, success rate " << s["success_rate"] << "\n"
            << "  orientation_error_deg " << s["orientation_error_deg"].dump() << "\n"
            << "  position_error_um " << s["position_error_um"].dump() << "\n"
            << "  steps " << s["steps"].dump() << "\n"
            << "summary: " << (a.out / "summary.json").string() << ", report: " << (a.out / "report.html").string() << "\n";
}

// Paper 002's peg-in-hole on randomised simulated benches (assembly/peg002_trial.h): summary.json
// with n, success_rate, registration_error_px {p50, p95}, lateral_error_um {p50, p95} (the peg's
// tip against the hole axis when the insertion starts, true), and report.html.
void run_peg002_trials(const TrialsArgs& a) {
  const std::filesystem::path bench_file = a.bench.empty() ? default_asset_dir() / "benches" / "paper002.json" : a.bench;
  const hw::BenchConfig base = hw::load_bench_config(bench_file);
  assembly::Peg002TrialOptions options;
  options.um_per_px = a.um_per_px;
  options.calibration_target_model = default_asset_dir() / "models" / "chessboard.glb";
  options.procedure.save_frames = false;
  options.check();
  assembly::MonteCarloOptions mc;
  mc.trials = a.n;
  mc.master_seed = a.seed;
  mc.progress_label = "peg002 trials";
  mc.jobs = a.jobs;
  mc.show_progress = !a.quiet;
  const auto trials = assembly::run_monte_carlo(
      [&](int index, std::uint64_t seed) {
        assembly::Peg002Trial trial(base, seed, options, &worker_context());
        return assembly::to_trial_record(trial.run(), index);
      },
      mc);
  assembly::TrialSummaryOptions so;
  so.title = "peg002: Monte-Carlo trials of paper 002's peg-in-hole";
  so.procedure = "peg002";
  so.fields = assembly::peg002_summary_fields();
  assembly::SummaryField predicted;
  predicted.scalar = "predicted_lateral_um";
  predicted.stats = {"p50", "p95", "max"};
  predicted.label = "predicted lateral error of the go/no-go (um)";
  so.fields.push_back(predicted);
  so.min_success_rate = 1.0;
  so.extra = {{"seed", a.seed},
              {"bench", bench_file.string()},
              {"um_per_px", a.um_per_px},
              {"definitions",
               {{"registration_error_px", "mean over the rod's and block's feature points of |calibrated projection of the "
                                          "registered pose - true projection of the true pose| (CCD-3, last registration)"},
                {"lateral_error_um", "distance of the peg's true tip from the true hole axis when the insertion starts "
                                     "(or when the procedure stopped in phase 3)"},
                {"success", "the peg inserted without a contact (a no-go counts as a failure)"}}}};
  assembly::write_trials_report(a.out, trials, so);
  const nlohmann::json s = assembly::trial_summary_json(trials, so);
  std::cout << "peg002: " << trials.size() << " trials at " << a.um_per_px << " um/px, success rate " << s["success_rate"]
            << "\n  registration_error_px " << s["registration_error_px"].dump() << "\n  lateral_error_um "
            << s["lateral_error_um"].dump() << "\nsummary: " << (a.out / "summary.json").string()
            << ", report: " << (a.out / "report.html").string() << "\n";
}

}  // namespace

void add_trials_command(CLI::App& app) {
  auto args = std::make_shared<TrialsArgs>();
  CLI::App* cmd = app.add_subcommand("trials", "Monte-Carlo trials of a procedure on randomised simulated benches");
  cmd->add_option("--procedure", args->procedure, "Which procedure (align000 or peg002)")
      ->check(CLI::IsMember({"align000", "peg002"}))
      ->capture_default_str();
  cmd->add_option("--n", args->n, "Number of trials")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--seed", args->seed, "Master seed (trial k uses a seed derived from it and k)")->capture_default_str();
  cmd->add_option("--bench", args->bench, "Bench file (default: assets/benches/paper000.json; paper002.json for peg002)");
  cmd->add_option("--out", args->out, "Output folder")->required();
  cmd->add_option("--controller", args->controller, "align000's controllers: fast or paper")
      ->check(CLI::IsMember({"fast", "paper"}))
      ->capture_default_str();
  cmd->add_option("--rotation-sigma-deg", args->rotation_sigma_deg, "Initial pose spread of each part, per axis (deg)")
      ->capture_default_str();
  cmd->add_option("--position-sigma-um", args->position_sigma_um, "Initial position spread of each part, per axis (um)")
      ->capture_default_str();
  cmd->add_option("--um-per-px", args->um_per_px, "peg002: CCD-3's resolution (3 to 5 um/px, its zoom range)")
      ->check(CLI::Range(3.0, 5.0))
      ->capture_default_str();
  cmd->add_option("--jobs", args->jobs, "Trials run at once, each on its own thread and OpenGL context")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_flag("--quiet", args->quiet, "No progress bar");
  cmd->callback([args] {
    if (args->procedure == "peg002") {
      run_peg002_trials(*args);
      return;
    }
    run_align000_trials(*args);
  });
}

}  // namespace loupe::app
