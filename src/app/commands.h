#pragma once
// Each subcommand of `loupe` registers itself on the CLI11 app and returns its exit code through
// the callback. Errors (loupe::Error) propagate to main(), which prints them.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

namespace loupe::app {

void add_render_command(CLI::App& app);
void add_session_command(CLI::App& app);
void add_view_command(CLI::App& app);
void add_model_info_command(CLI::App& app);
void add_stage_command(CLI::App& app);
void add_camera_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_raycast_command(CLI::App& app);
void add_features_command(CLI::App& app);
void add_calib_intrinsics_command(CLI::App& app);
void add_calib_jacobians_command(CLI::App& app);
void add_calib_virtual_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_trials_command(CLI::App& app);
void add_register_command(CLI::App& app);
void add_gui_command(CLI::App& app);
void add_report_command(CLI::App& app);

// The subcommand `name` of app that groups several commands (`loupe calib intrinsics`, `loupe calib
// virtual`, ...), created on first use, so that each command's file adds itself to the group.
CLI::App& command_group(CLI::App& app, const std::string& name, const std::string& description);

// loupe's data folder (benches/, scenes/, models/): $LOUPE_ASSET_DIR if set, else the first of
// asset_dir_candidates() that holds it. Throws loupe::Error naming where it looked when none does.
// Used only for defaults; every path can be given on the command line.
std::filesystem::path default_asset_dir();
// Where an installed or built binary looks, in order: <binary>/../share/loupe, the install
// prefix's share/loupe, the source tree's assets/.
std::vector<std::filesystem::path> asset_dir_candidates();

}  // namespace loupe::app
