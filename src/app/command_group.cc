#include <CLI/CLI.hpp>

#include "app/commands.h"

namespace loupe::app {

CLI::App& command_group(CLI::App& app, const std::string& name, const std::string& description) {
  try {
    return *app.get_subcommand(name);
  } catch (const CLI::OptionNotFound&) {
    // not made yet
  }
  CLI::App* group = app.add_subcommand(name, description);
  group->require_subcommand(1);
  return *group;
}

}  // namespace loupe::app
