// `loupe trials --procedure align000|peg002 --n N --seed S [--bench FILE] --out DIR`: Monte-Carlo
// trials (issue 6 §5, issue 15 §1) of a procedure, each trial on its own simulated bench as made
// (cameras, stages, parts: the trial's seed in the bench file), calibrated as a lab would (the
// Jacobians for align000; Zhang from imaged boards and the virtual camera for peg002), with a
// progress bar; writes DIR/summary.json (n, success_rate, orientation_error_deg {p50, p95, max},
// position_error_um {p50, p95, max}, steps {p50, max}, ... against the truth, and the failures by
// stage and kind), DIR/report.html and DIR/trials.json (assembly/trial_shards.h).
// --same-bench keeps one bench as made (the master seed's) for every trial, calibrated once for
// align000; only the parts, initial poses and noise vary. --jobs N runs N trials at once, each
// worker thread with its own EGL context. --shard K/N runs every N-th trial from the K-th, and
// `loupe trials merge DIR... --out DIR` joins the shards' folders into the whole run's.
#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include "app/commands.h"
#include "assembly/align000_trial.h"
#include "assembly/peg002_trial.h"
#include "assembly/monte_carlo.h"
#include "assembly/trial_shards.h"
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
  bool same_bench = false;
  std::string shard = "1/1";
  double deviation_scale = 1.0;  // the benches as made, against the tolerances their file declares
  bool ccd3_z_only = false;       // peg002: no Z alignment in the side camera at the entrance
};

struct MergeArgs {
  std::vector<std::filesystem::path> dirs;
  std::filesystem::path out;
  bool quiet = false;
};

assembly::MonteCarloOptions monte_carlo_options(const TrialsArgs& a, const std::string& label) {
  assembly::MonteCarloOptions mc;
  mc.trials = a.n;
  mc.master_seed = a.seed;
  mc.progress_label = label;
  mc.jobs = a.jobs;
  mc.show_progress = !a.quiet;
  const assembly::TrialShard shard = assembly::parse_trial_shard(a.shard);
  mc.shard_index = shard.index;
  mc.shard_count = shard.count;
  return mc;
}

double scalar_or_nan(const assembly::TrialRecord& r, const char* key) {
  const auto it = r.scalars.find(key);
  return it == r.scalars.end() ? std::nan("") : it->second;
}

// The start of a trial's progress line: which trial, and how it ended (the bar alone says nothing
// of why a trial failed).
std::string trial_line(const assembly::TrialRecord& r) {
  return "\ntrial " + std::to_string(r.index) + " (seed " + std::to_string(r.seed) +
         "): " + (r.success ? "inserted" : "FAILED in " + r.stage + ": " + r.failure_reason);
}

// What the trials found, on stdout: the figures, then the failures by stage and kind.
void print_summary(const assembly::TrialsRun& run, const std::filesystem::path& out) {
  const nlohmann::json s = assembly::trial_summary_json(run.trials, run.options);
  std::cout << run.options.procedure << ": " << run.trials.size() << " trials";
  if (!run.shard.whole()) std::cout << " (shard " << assembly::to_string(run.shard) << " of " << run.n << ")";
  if (run.options.extra.contains("um_per_px")) std::cout << " at " << run.options.extra["um_per_px"].get<double>() << " um/px";
  std::cout << ", success rate " << s["success_rate"] << "\n";
  for (const auto& f : run.options.fields) std::cout << "  " << f.scalar << " " << s[f.scalar].dump() << "\n";
  for (const auto& [stage, entry] : s["failures_by_stage"].items()) {
    std::cout << "  failed in " << stage << ": " << entry["n"] << "\n";
    for (const auto& [kind, count] : entry["kinds"].items()) std::cout << "    " << count << " x " << kind << "\n";
  }
  std::cout << "summary: " << (out / "summary.json").string() << ", report: " << (out / "report.html").string() << "\n";
}

// Each worker thread renders through an OpenGL context of its own (a context is current on one
// thread at a time).
GlContext& worker_context() {
  thread_local std::unique_ptr<EglContext> context;
  if (!context) context = EglContext::create();
  return *context;
}

// The bench file, its benches made with --deviation-scale times the departures it declares.
hw::BenchConfig bench_as_made(const std::filesystem::path& file, const TrialsArgs& a) {
  hw::BenchConfig c = hw::load_bench_config(file);
  c.truth.deviation_scale *= a.deviation_scale;
  return c;
}

void run_align000_trials(const TrialsArgs& a) {
  const std::filesystem::path bench_file = a.bench.empty() ? default_asset_dir() / "benches" / "paper000.json" : a.bench;
  const hw::BenchConfig base = bench_as_made(bench_file, a);
  assembly::Align000TrialOptions options;
  options.procedure = a.controller == "paper" ? assembly::Align000Options::paper() : assembly::Align000Options::fast();
  options.procedure.keep_snapshots = false;
  options.procedure.save_snapshot_frames = false;
  options.initial_rotation_sigma_deg = a.rotation_sigma_deg;
  options.initial_position_sigma_mm = a.position_sigma_um / 1000.0;
  // --same-bench: one bench as made (the master seed's cameras and stages), calibrated once as a
  // lab would; each trial has its own parts, initial poses and noise. Otherwise every trial builds
  // and calibrates the bench its seed makes.
  if (a.same_bench) options.bench_seed = a.seed;
  options.check();
  assembly::MonteCarloOptions mc = monte_carlo_options(a, "align000 trials");
  std::optional<assembly::Align000Calibration> calibration;
  if (a.same_bench) {
    if (!a.quiet) std::cout << "align000: calibrating the Jacobians on the bench of seed " << a.seed << " ..." << std::endl;
    assembly::Align000Trial first(base, a.seed, options, &worker_context());
    assembly::Align000Outcome outcome;
    if (!first.calibrate(outcome)) throw Error("align000 trials: " + outcome.reason);
    calibration = assembly::Align000Calibration::from_run(*first.calibration());
  }
  // One line per trial as it ends.
  mc.on_trial = [&](const assembly::TrialRecord& r) {
    if (a.quiet) return;
    std::cerr << trial_line(r) << "; orientation " << scalar_or_nan(r, "orientation_error_deg") << " deg, position "
              << scalar_or_nan(r, "position_error_um") << " um, steps " << scalar_or_nan(r, "steps") << "\n";
  };
  assembly::TrialsRun run;
  run.trials = assembly::run_monte_carlo(
      [&](int index, std::uint64_t seed) {
        assembly::Align000Trial trial(base, seed, options, &worker_context());
        if (!calibration) return assembly::to_trial_record(trial.run(), index);
        assembly::Align000Outcome outcome;
        try {
          trial.align(*calibration, outcome);
        } catch (const std::exception& e) {
          outcome.success = false;
          outcome.reason = std::string("exception: ") + e.what();
        }
        return assembly::to_trial_record(outcome, index);
      },
      mc);

  assembly::TrialSummaryOptions& so = run.options;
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
              {"bench_per_trial", !a.same_bench},
              {"deviation_scale", base.truth.deviation_scale},
              {"calibration", a.same_bench ? "the Jacobians calibrated once, on the bench as made by the seed; each trial "
                                             "its own parts, initial poses and noise"
                                           : "each trial its own bench as made by its seed (cameras, stages, parts, "
                                             "noise), its Jacobians calibrated on it"},
              {"frames_per_cycle", options.procedure.frames_per_cycle},
              {"controller", a.controller},
              {"initial_rotation_sigma_deg", a.rotation_sigma_deg},
              {"initial_position_sigma_um", a.position_sigma_um},
              {"definitions",
               {{"orientation_error_deg", "max over A's X, Y, Z of |B's rotation relative to A| (truth), end of position alignment"},
                {"position_error_um", "max over A's X, Y of where B's axis crosses A's top face (truth)"},
                {"steps", "control cycles of coarse + fine orientation + position alignment"}}}};
  run.n = a.n;
  run.shard = assembly::parse_trial_shard(a.shard);
  assembly::write_trials_run(a.out, run);
  print_summary(run, a.out);
}

// Paper 002's peg-in-hole on randomised simulated benches (assembly/peg002_trial.h): summary.json
// with n, success_rate, registration_error_px {p50, p95}, lateral_error_um {p50, p95} (the peg's
// tip against the hole axis when the insertion starts, true), and report.html. Each trial's
// operator calibrates CCD-3 (Zhang from imaged boards, then the procedure's virtual camera).
void run_peg002_trials(const TrialsArgs& a) {
  const std::filesystem::path bench_file = a.bench.empty() ? default_asset_dir() / "benches" / "paper002.json" : a.bench;
  const hw::BenchConfig base = bench_as_made(bench_file, a);
  assembly::Peg002TrialOptions options;
  options.um_per_px = a.um_per_px;
  options.calibration_target_model = default_asset_dir() / "models" / "chessboard.glb";
  options.procedure.save_frames = false;
  options.procedure.side_camera_z = !a.ccd3_z_only;
  if (a.same_bench) options.bench_seed = a.seed;
  options.check();
  assembly::MonteCarloOptions mc = monte_carlo_options(a, "peg002 trials");
  mc.on_trial = [&](const assembly::TrialRecord& r) {
    if (a.quiet) return;
    std::cerr << trial_line(r) << "; lateral " << scalar_or_nan(r, "lateral_error_um") << " um (predicted "
              << scalar_or_nan(r, "predicted_lateral_um") << "), registration " << scalar_or_nan(r, "registration_error_px")
              << " px\n";
  };
  assembly::TrialsRun run;
  run.trials = assembly::run_monte_carlo(
      [&](int index, std::uint64_t seed) {
        assembly::Peg002Trial trial(base, seed, options, &worker_context());
        return assembly::to_trial_record(trial.run(), index);
      },
      mc);
  assembly::TrialSummaryOptions& so = run.options;
  so.title = "peg002: Monte-Carlo trials of paper 002's peg-in-hole";
  so.procedure = "peg002";
  so.fields = assembly::peg002_summary_fields();
  assembly::SummaryField predicted;
  predicted.scalar = "predicted_lateral_um";
  predicted.stats = {"p50", "p95", "max"};
  predicted.label = "predicted lateral error of the go/no-go (um)";
  so.fields.push_back(predicted);
  if (!a.ccd3_z_only) {
    assembly::SummaryField side;
    side.scalar = "side_z_error_um";
    side.stats = {"min", "p50", "mean", "max"};
    side.label = "side camera's Z (hole - tip) minus the truth at the last measurement (um)";
    so.fields.push_back(side);
  }
  so.min_success_rate = 1.0;
  so.extra = {{"seed", a.seed},
              {"bench", bench_file.string()},
              {"bench_per_trial", !a.same_bench},
              {"deviation_scale", base.truth.deviation_scale},
              {"um_per_px", a.um_per_px},
              {"side_camera_z", !a.ccd3_z_only},
              {"definitions",
               {{"registration_error_px", "mean over the rod's and block's feature points of |calibrated projection of the "
                                          "registered pose - true projection of the true pose| (CCD-3, last registration)"},
                {"lateral_error_um", "distance of the peg's true tip from the true hole axis when the insertion starts "
                                     "(or when the procedure stopped in phase 3)"},
                {"success", "the peg inserted without a contact (a no-go counts as a failure)"}}}};
  run.n = a.n;
  run.shard = assembly::parse_trial_shard(a.shard);
  assembly::write_trials_run(a.out, run);
  print_summary(run, a.out);
}

void merge_trials(const MergeArgs& a) {
  std::vector<assembly::TrialsRun> shards;
  for (const auto& dir : a.dirs) shards.push_back(assembly::read_trials_run(dir));
  const assembly::TrialsRun whole = assembly::merge_trial_runs(shards);
  assembly::write_trials_run(a.out, whole);
  if (!a.quiet) std::cout << "merged " << shards.size() << " shard(s) of " << whole.n << " trials\n";
  print_summary(whole, a.out);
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
  // Required unless merging (checked in the callback: a subcommand's parent checks its own).
  cmd->add_option("--out", args->out, "Output folder (required)");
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
  cmd->add_flag("--same-bench", args->same_bench,
                "One bench as made (the master seed's) for every trial, calibrated once; only parts, poses and noise vary");
  cmd->add_option("--shard", args->shard,
                  "K/N: run every N-th trial from the K-th (1 <= K <= N), with the seeds of the whole run; join the "
                  "folders with `loupe trials merge`")
      ->capture_default_str();
  cmd->add_option("--deviation-scale", args->deviation_scale,
                  "Make each bench with this many times the departures from nominal its file declares (cameras, "
                  "optics, stages, parts); the procedures keep the declared tolerances")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  cmd->add_flag("--ccd3-z-only", args->ccd3_z_only,
                "peg002: Z from CCD-3 alone, as paper 002 does, without aligning it again at the hole's entrance in the "
                "side camera CCD-2");
  cmd->add_flag("--quiet", args->quiet, "No progress bar");

  auto merge_args = std::make_shared<MergeArgs>();
  CLI::App* merge = cmd->add_subcommand("merge", "Join the folders of a run's shards (--shard K/N) into the whole run's");
  merge->add_option("dirs", merge_args->dirs, "The shards' output folders (each holds trials.json)")
      ->required()
      ->check(CLI::ExistingPath);
  merge->add_option("--out", merge_args->out, "Output folder of the whole run")->required();
  merge->add_flag("--quiet", merge_args->quiet, "Only the summary");
  merge->callback([merge_args] { merge_trials(*merge_args); });

  cmd->callback([args, merge] {
    if (merge->parsed()) return;
    if (args->out.empty()) throw CLI::RequiredError("--out");
    assembly::parse_trial_shard(args->shard);  // a bad shard is refused before anything runs
    if (args->procedure == "peg002") {
      run_peg002_trials(*args);
      return;
    }
    run_align000_trials(*args);
  });
}

}  // namespace loupe::app
