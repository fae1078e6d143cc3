// loupe: the command line. Each subcommand is a thin front end over the library modules.
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>

#include "app/commands.h"
#include "core/error.h"

namespace loupe::app {

std::filesystem::path default_asset_dir() {
  if (const char* env = std::getenv("LOUPE_ASSET_DIR"); env != nullptr && *env != '\0') return env;
  return LOUPE_BUILT_ASSET_DIR;
}

}  // namespace loupe::app

int main(int argc, char** argv) {
  CLI::App app{"loupe: AR workstation for microscope-guided microassembly"};
  app.require_subcommand(1);
  loupe::app::add_session_command(app);
  loupe::app::add_render_command(app);
  loupe::app::add_view_command(app);
  loupe::app::add_model_info_command(app);
  loupe::app::add_stage_command(app);
  loupe::app::add_camera_command(app);
  loupe::app::add_bench_command(app);
  loupe::app::add_raycast_command(app);
  loupe::app::add_features_command(app);
  loupe::app::add_calib_intrinsics_command(app);
  loupe::app::add_calib_jacobians_command(app);
  loupe::app::add_calib_virtual_command(app);
  loupe::app::add_run_command(app);
  loupe::app::add_trials_command(app);
  loupe::app::add_register_command(app);
  loupe::app::add_gui_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "loupe: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
