// loupe: the command line. Each subcommand is a thin front end over the library modules.
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <utility>
#include <vector>

#include "app/commands.h"
#include "app/cli_reference.h"
#include "core/build_info.h"
#include "core/error.h"
#include "core/printable_text.h"

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f) must fail the write that meets it, as a full disk does, and not
  // kill loupe mid-move: the error then stops the procedure and its stages safely.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"loupe: AR workstation for microscope-guided microassembly"};
  app.require_subcommand(1);
  app.set_version_flag("--version", loupe::loupe_version_line(), "Print the version and the git commit it was built from");
  // In the order --help lists them (by group, the main job first).
  loupe::app::add_run_command(app);
  loupe::app::add_gui_command(app);
  loupe::app::add_calib_intrinsics_command(app);
  loupe::app::add_calib_jacobians_command(app);
  loupe::app::add_calib_virtual_command(app);
  loupe::app::add_trials_command(app);
  loupe::app::add_register_command(app);
  loupe::app::add_report_command(app);
  loupe::app::add_session_command(app);
  loupe::app::add_render_command(app);
  loupe::app::add_view_command(app);
  loupe::app::add_model_info_command(app);
  loupe::app::add_raycast_command(app);
  loupe::app::add_features_command(app);
  loupe::app::add_bench_command(app);
  loupe::app::add_stage_command(app);
  loupe::app::add_camera_command(app);
  loupe::app::add_reference_commands(app);
  const std::pair<const char*, std::vector<const char*>> groups[] = {
      {"The main job", {"run"}},
      {"Operating and calibrating", {"gui", "calib", "trials", "register", "report"}},
      {"Looking at scenes, images and devices",
       {"session", "render", "view", "model-info", "raycast", "features", "bench", "stage", "camera"}},
      {"Setup", {"completion"}}};
  for (const auto& [group, names] : groups) {
    for (const char* name : names) app.get_subcommand(name)->group(group);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "loupe: error: " << loupe::printable_text(e.what()) << '\n';  // not every exception is ours
    return 1;
  }
  return 0;
}
