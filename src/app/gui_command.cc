// `loupe gui`: the operator's window over either bench (see src/ui and assembly/workstation.h).
#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "ui/gui_app.h"

namespace loupe::app {
namespace {

struct GuiArgs {
  std::filesystem::path bench, calibration, out;
  bool simulate = false;
  std::string procedure;
  std::uint64_t seed = 1;
  double um_per_px = 3.0;
  int width = 1600, height = 1000;
  std::string wizard;
};

void run(const GuiArgs& a) {
  ui::require_display();  // before anything slow: the clear error first
  ui::GuiOptions o;
  std::filesystem::path bench = a.bench;
  if (bench.empty()) {
    bench = default_asset_dir() / "benches" / (a.procedure == "align000" ? "paper000.json" : "paper002.json");
  }
  o.workstation.bench.bench_file = bench;
  o.workstation.bench.simulate = a.simulate;
  o.workstation.bench.calibration_file = a.calibration;
  o.workstation.bench.seed = a.seed;
  o.workstation.bench.um_per_px = a.um_per_px;
  o.workstation.bench.procedure = a.procedure;
  o.workstation.bench.check();
  o.workstation.out_dir = a.out;
  o.workstation.calibration_target_model = default_asset_dir() / "models" / "chessboard.glb";
  o.wizard_camera = a.wizard;
  o.width = a.width;
  o.height = a.height;
  ui::run_gui(o);
}

}  // namespace

void add_gui_command(CLI::App& app) {
  auto args = std::make_shared<GuiArgs>();
  CLI::App* cmd = app.add_subcommand("gui", "The operator's window: live camera views with the AR overlay, stages, "
                                            "emergency stop, the procedures step by step (needs a display)");
  cmd->add_option("--bench", args->bench, "Bench file (default: assets/benches/paper002.json; paper000.json for "
                                          "--procedure align000)");
  cmd->add_flag("--simulate", args->simulate, "Simulate the bench even when its file has a hardware section");
  cmd->add_option("--procedure", args->procedure, "Which paper's procedure: align000 or peg002 (default: by the bench)")
      ->check(CLI::IsMember({"align000", "peg002"}));
  cmd->add_option("--calibration", args->calibration, "Calibration set (YAML) for the overlay and the procedures")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "Folder for the sessions of the procedures run from the window");
  cmd->add_option("--seed", args->seed, "Seed of the simulated bench as made")->capture_default_str();
  cmd->add_option("--um-per-px", args->um_per_px, "peg002: CCD-3's resolution (3 to 5 um/px)")
      ->check(CLI::Range(3.0, 5.0))
      ->capture_default_str();
  cmd->add_option("--wizard", args->wizard,
                  "Open the calibration wizard on this camera (Zhang's intrinsics from a chessboard; saves into "
                  "--calibration, or OUT/calibration.yml)");
  cmd->add_option("--width", args->width, "Window width")->check(CLI::Range(640, 8192));
  cmd->add_option("--height", args->height, "Window height")->check(CLI::Range(480, 8192));
  cmd->callback([args] { run(*args); });
}

}  // namespace loupe::app
